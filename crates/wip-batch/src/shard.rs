//! `--shard I/K`: one task of a job array runs the jobs whose index is I modulo K.

use crate::error::BatchError;

/// Shard `index` of `count`: the jobs whose index modulo `count` is `index`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    /// I, 0 ≤ I < K.
    pub index: usize,
    /// K ≥ 1.
    pub count: usize,
}

impl Shard {
    /// Whether this shard runs the job of index `job`.
    pub fn keeps(self, job: usize) -> bool {
        job % self.count == self.index
    }
}

impl std::str::FromStr for Shard {
    type Err = BatchError;
    /// `I/K`, with 0 ≤ I < K.
    fn from_str(s: &str) -> Result<Shard, BatchError> {
        let bad = || BatchError::Shard { given: s.into() };
        let (i, k) = s.split_once('/').ok_or_else(bad)?;
        let index: usize = i.trim().parse().map_err(|_| bad())?;
        let count: usize = k.trim().parse().map_err(|_| bad())?;
        if count == 0 || index >= count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_read_from_i_over_k() {
        assert_eq!(
            "1/4".parse::<Shard>().unwrap(),
            Shard { index: 1, count: 4 }
        );
        for bad in ["4/4", "0/0", "x", "1/", "-1/3", "6/4"] {
            assert!(
                matches!(bad.parse::<Shard>(), Err(BatchError::Shard { given }) if given == bad),
                "{bad}"
            );
        }
    }
}
