//! Progress bars of the long commands (`run`, `suite`, `dataset generate`): one style, and the
//! running count of outcomes that suites and datasets show.

use gracht_world::OutcomeKind;
use indicatif::{ProgressBar, ProgressStyle};
use std::sync::Mutex;

/// A bar of `len` steps (hidden when `quiet`), `{unit}` after the count, and a message.
pub fn bar(len: u64, unit: &str, quiet: bool) -> ProgressBar {
    let bar = if quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(len)
    };
    let template = if unit.is_empty() {
        "{spinner} {elapsed_precise} [{bar:30}] {msg}".to_string()
    } else {
        format!(
            "{{spinner}} {{elapsed_precise}} [{{bar:30}}] {{pos}}/{{len}} {unit}, ETA {{eta}} {{msg}}"
        )
    };
    bar.set_style(
        ProgressStyle::with_template(&template)
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    bar
}

/// Outcomes counted as episodes finish, from any thread.
#[derive(Debug, Default)]
pub struct OutcomeCounts(Mutex<[usize; 3]>);

impl OutcomeCounts {
    /// Counts one more `kind`; returns the bar's message, e.g.
    /// `(success 3 / collision 0 / deadlock 1)`.
    pub fn add(&self, kind: OutcomeKind) -> String {
        let mut c = self.0.lock().unwrap_or_else(|p| p.into_inner());
        let i = OutcomeKind::ALL
            .iter()
            .position(|k| *k == kind)
            .unwrap_or(0);
        c[i] += 1;
        let parts: Vec<String> = OutcomeKind::ALL
            .iter()
            .zip(c.iter())
            .map(|(k, n)| format!("{} {n}", k.label()))
            .collect();
        format!("({})", parts.join(" / "))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_outcomes() {
        let c = OutcomeCounts::default();
        c.add(OutcomeKind::Success);
        assert_eq!(
            c.add(OutcomeKind::Deadlock),
            "(success 1 / collision 0 / deadlock 1)"
        );
    }
}
