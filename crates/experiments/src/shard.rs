//! Shards: a part `index/count` of a sweep (dataset experiments, suite episodes), so that a Slurm
//! job array (or any indexed job) can run a sweep on many machines and `merge` join the parts.

use std::collections::HashMap;

/// A shard `index/count`: the items whose number `k` has `k mod count = index`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    pub index: usize,
    pub count: usize,
}

impl Shard {
    pub const ALL: Shard = Shard { index: 0, count: 1 };

    pub fn contains(&self, id: u64) -> bool {
        id % self.count as u64 == self.index as u64
    }

    pub fn is_all(&self) -> bool {
        self.count == 1
    }

    /// The shard of a `--shard` argument: `i/n`, or `slurm` for the task of a Slurm job array
    /// (`SLURM_ARRAY_TASK_ID` − `SLURM_ARRAY_TASK_MIN` of `SLURM_ARRAY_TASK_COUNT`, so an array
    /// `--array=1-4` works as well as `0-3`).
    pub fn parse_arg(s: &str) -> Result<Shard, String> {
        if s.trim() == "slurm" {
            let env: HashMap<String, String> = std::env::vars().collect();
            Self::from_slurm_env(&env)
        } else {
            s.parse()
        }
    }

    /// The shard of a Slurm array task from its environment.
    pub fn from_slurm_env(env: &HashMap<String, String>) -> Result<Shard, String> {
        let var = |name: &str| -> Result<usize, String> {
            let v = env.get(name).ok_or_else(|| {
                format!(
                    "--shard slurm: {name} is not set (run it as a task of a Slurm job array, sbatch --array=0-N)"
                )
            })?;
            v.trim()
                .parse()
                .map_err(|_| format!("--shard slurm: {name}=`{v}` is not a number"))
        };
        let id = var("SLURM_ARRAY_TASK_ID")?;
        let count = var("SLURM_ARRAY_TASK_COUNT")?;
        let min = match env.get("SLURM_ARRAY_TASK_MIN") {
            Some(_) => var("SLURM_ARRAY_TASK_MIN")?,
            None => 0,
        };
        if count == 0 || id < min || id - min >= count {
            return Err(format!(
                "--shard slurm: task {id} of an array of {count} starting at {min} is not a shard (the array must be a contiguous range, e.g. --array=0-{})",
                count.max(1) - 1
            ));
        }
        Ok(Shard {
            index: id - min,
            count,
        })
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

impl std::str::FromStr for Shard {
    type Err = String;
    /// `i/n` with 0 ≤ i < n.
    fn from_str(s: &str) -> Result<Self, String> {
        let (i, n) = s
            .split_once('/')
            .ok_or_else(|| format!("shard `{s}`: expected i/n (e.g. 0/4) or slurm"))?;
        let i: usize = i
            .trim()
            .parse()
            .map_err(|_| format!("shard `{s}`: `{i}` is not a number"))?;
        let n: usize = n
            .trim()
            .parse()
            .map_err(|_| format!("shard `{s}`: `{n}` is not a number"))?;
        if n == 0 || i >= n {
            return Err(format!("shard `{s}`: need 0 ≤ i < n"));
        }
        Ok(Shard { index: i, count: n })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn env(pairs: &[(&str, &str)]) -> HashMap<String, String> {
        pairs
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect()
    }

    #[test]
    fn shards_from_text_and_from_slurm() {
        assert_eq!("2/4".parse::<Shard>(), Ok(Shard { index: 2, count: 4 }));
        assert!("4/4".parse::<Shard>().is_err());
        assert!("x/4".parse::<Shard>().unwrap_err().contains("`x`"));
        let s = Shard::from_slurm_env(&env(&[
            ("SLURM_ARRAY_TASK_ID", "3"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
            ("SLURM_ARRAY_TASK_MIN", "1"),
        ]));
        assert_eq!(s, Ok(Shard { index: 2, count: 4 }));
        let s = Shard::from_slurm_env(&env(&[
            ("SLURM_ARRAY_TASK_ID", "0"),
            ("SLURM_ARRAY_TASK_COUNT", "3"),
        ]));
        assert_eq!(s, Ok(Shard { index: 0, count: 3 }));
        let e = Shard::from_slurm_env(&env(&[("SLURM_ARRAY_TASK_COUNT", "3")])).unwrap_err();
        assert!(e.contains("SLURM_ARRAY_TASK_ID is not set"), "{e}");
        // A stepped array (--array=0-6:2) is not a contiguous range of shards.
        let e = Shard::from_slurm_env(&env(&[
            ("SLURM_ARRAY_TASK_ID", "6"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
            ("SLURM_ARRAY_TASK_MIN", "0"),
        ]))
        .unwrap_err();
        assert!(e.contains("contiguous"), "{e}");
        assert!(Shard::ALL.contains(17) && Shard::ALL.is_all());
        assert_eq!(Shard { index: 1, count: 3 }.to_string(), "1/3");
    }
}
