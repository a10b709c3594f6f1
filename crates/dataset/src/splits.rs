//! `splits.json`: which experiments are for training, validation and test.

use crate::error::DatasetError;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Train / validation / test experiment ids (each sorted; disjoint).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Splits {
    /// How the split was made, in words.
    pub rule: String,
    pub train: Vec<u64>,
    pub validation: Vec<u64>,
    pub test: Vec<u64>,
}

/// One of the three parts of a split.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Split {
    Train,
    Validation,
    Test,
}

impl Split {
    pub fn label(self) -> &'static str {
        match self {
            Split::Train => "train",
            Split::Validation => "validation",
            Split::Test => "test",
        }
    }
}

impl std::str::FromStr for Split {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "train" => Ok(Split::Train),
            "validation" | "val" => Ok(Split::Validation),
            "test" => Ok(Split::Test),
            other => Err(format!(
                "unknown split `{other}` (expected train, validation or test)"
            )),
        }
    }
}

impl Splits {
    /// The experiment ids of one part.
    pub fn ids(&self, split: Split) -> &[u64] {
        match split {
            Split::Train => &self.train,
            Split::Validation => &self.validation,
            Split::Test => &self.test,
        }
    }

    /// Reads a `splits.json`; a malformed file or overlapping parts are errors naming the file.
    pub fn read(path: &Path) -> Result<Self, DatasetError> {
        let text = gracht_world::files::read_text(path)?;
        let s: Splits =
            serde_json::from_str(&text).map_err(|e| DatasetError::format(path, e.to_string()))?;
        let mut all: Vec<u64> = s
            .train
            .iter()
            .chain(&s.validation)
            .chain(&s.test)
            .copied()
            .collect();
        all.sort_unstable();
        if let Some(w) = all.windows(2).find(|w| w[0] == w[1]) {
            return Err(DatasetError::format(
                path,
                format!("experiment {} is in more than one split", w[0]),
            ));
        }
        Ok(s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_and_rejects_overlaps() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("splits.json");
        std::fs::write(
            &p,
            r#"{"rule":"r","train":[1,2],"validation":[3],"test":[4]}"#,
        )
        .unwrap();
        let s = Splits::read(&p).unwrap();
        assert_eq!(s.ids(Split::Validation), &[3]);
        std::fs::write(
            &p,
            r#"{"rule":"r","train":[1,2],"validation":[2],"test":[]}"#,
        )
        .unwrap();
        let e = Splits::read(&p).unwrap_err().to_string();
        assert!(
            e.contains("splits.json") && e.contains("experiment 2"),
            "{e}"
        );
        assert_eq!("val".parse::<Split>(), Ok(Split::Validation));
        assert!("nope".parse::<Split>().is_err());
    }
}
