//! Output files, written atomically: every file is prepared in memory, written under a
//! temporary name in the output folder, and renamed into place only when all of them have
//! been written. A failure removes the temporaries, so no partial file is left.

use armhand::sim::Trajectory;
use std::fs;
use std::io::Write as _;
use std::path::{Path, PathBuf};

/// A set of files to write together.
#[derive(Debug, Default)]
pub struct OutputSet {
    files: Vec<(String, Vec<u8>)>,
}

impl OutputSet {
    /// Adds a file `name` (relative to the output folder) with its bytes.
    pub fn add(&mut self, name: &str, bytes: impl Into<Vec<u8>>) {
        self.files.push((name.to_string(), bytes.into()));
    }

    /// The bytes of file `name`, if added.
    pub fn get(&self, name: &str) -> Option<&[u8]> {
        self.files
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, b)| b.as_slice())
    }

    /// The names, in order.
    pub fn names(&self) -> impl Iterator<Item = &str> {
        self.files.iter().map(|(n, _)| n.as_str())
    }

    /// Writes every file into `dir` (created if absent), all or none.
    pub fn commit(&self, dir: &Path) -> anyhow::Result<()> {
        let created = !dir.exists();
        fs::create_dir_all(dir)
            .map_err(|e| anyhow::anyhow!("cannot create output folder {}: {e}", dir.display()))?;
        let pid = std::process::id();
        let mut temps: Vec<(PathBuf, PathBuf)> = Vec::with_capacity(self.files.len());
        let result = (|| -> anyhow::Result<()> {
            for (name, bytes) in &self.files {
                let fin = dir.join(name);
                let tmp = dir.join(format!(".{name}.{pid}.tmp"));
                temps.push((tmp.clone(), fin.clone()));
                let mut f = fs::File::create(&tmp)
                    .map_err(|e| anyhow::anyhow!("cannot write {}: {e}", tmp.display()))?;
                f.write_all(bytes)
                    .and_then(|_| f.sync_all())
                    .map_err(|e| anyhow::anyhow!("cannot write {}: {e}", tmp.display()))?;
            }
            for (tmp, fin) in &temps {
                fs::rename(tmp, fin).map_err(|e| {
                    anyhow::anyhow!("cannot move {} into place: {e}", fin.display())
                })?;
            }
            Ok(())
        })();
        if result.is_err() {
            for (tmp, _) in &temps {
                let _ = fs::remove_file(tmp);
            }
            if created {
                let _ = fs::remove_dir(dir);
            }
        }
        result
    }
}

/// The columns of `run.csv` for `fingers` fingers (scenario.md's list for three).
pub fn csv_header(fingers: usize) -> String {
    let mut cols: Vec<String> = [
        "t", "q1", "q2", "q1_ref", "q2_ref", "x", "y", "x_ref", "y_ref", "e_xy", "tau1", "tau2",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    cols.extend((1..=fingers).map(|i| format!("F{i}")));
    cols.push("F_ref".into());
    cols.extend((1..=fingers).map(|i| format!("p{i}")));
    cols.join(",")
}

/// `run.csv`: the header and one row per `every`-th recorded sample (the last sample is
/// always included). Numbers are written in their shortest round-trip form (`ryu`), so the
/// same run gives the same bytes.
pub fn csv(traj: &Trajectory, every: usize) -> String {
    let fingers = traj.force.len();
    let n = traj.len();
    let mut out = String::with_capacity(n / every.max(1) * (20 + 4 * fingers) * 12 + 256);
    out.push_str(&csv_header(fingers));
    out.push('\n');
    let mut buf = ryu::Buffer::new();
    let mut push = |out: &mut String, v: f64, first: bool| {
        if !first {
            out.push(',');
        }
        out.push_str(buf.format_finite(v));
    };
    let every = every.max(1);
    for k in (0..n).filter(|&k| k % every == 0 || k + 1 == n) {
        push(&mut out, traj.t[k], true);
        for v in [
            traj.q[k][0],
            traj.q[k][1],
            traj.q_ref[k][0],
            traj.q_ref[k][1],
            traj.p[k][0],
            traj.p[k][1],
            traj.p_ref[k][0],
            traj.p_ref[k][1],
            traj.e_xy[k],
            traj.tau[k][0],
            traj.tau[k][1],
        ] {
            push(&mut out, v, false);
        }
        for f in &traj.force {
            push(&mut out, f[k], false);
        }
        push(&mut out, traj.f_ref[k], false);
        for p in &traj.pressure {
            push(&mut out, p[k], false);
        }
        out.push('\n');
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_matches_scenario_md_for_three_fingers() {
        assert_eq!(
            csv_header(3),
            "t,q1,q2,q1_ref,q2_ref,x,y,x_ref,y_ref,e_xy,tau1,tau2,F1,F2,F3,F_ref,p1,p2,p3"
        );
    }

    #[test]
    fn failed_commit_leaves_no_file() {
        let dir = tempfile::tempdir().unwrap();
        let mut set = OutputSet::default();
        set.add("a.txt", "a");
        set.add("sub/b.txt", "b"); // the folder `sub` does not exist: this write fails
        assert!(set.commit(dir.path()).is_err());
        assert_eq!(fs::read_dir(dir.path()).unwrap().count(), 0);
    }
}
