//! Output files, all or none, and the guards around them.
//!
//! - [`Staging`]: a command's outputs are written into a temporary sibling of the output
//!   folder (`.NAME.armhand-PID.new`), with whatever else the folder holds linked in, and
//!   the two folders are swapped by one `renameat2(RENAME_EXCHANGE)`: a kill at any moment
//!   leaves the folder with every old file or every new one. Leftover temporaries of a
//!   killed command are removed by the next command that locks the folder.
//! - [`FolderLock`]: an advisory lock (`flock`) on the output folder, held while a command
//!   writes into it; a second command is refused at once, and the kernel drops the lock of a
//!   killed process, so a stale lock never blocks.
//! - [`read_input`]: input files are read only when they are regular files (or `-`,
//!   standard input) no larger than a bound ([`MAX_SCENARIO_BYTES`], [`MAX_DATA_BYTES`]),
//!   checked before reading.
//! - [`OutputSet`]: a few files written into a folder together (used for single files such
//!   as `synth --out` and `identify --write`): temporaries renamed into place.

use crate::Failure;
use anyhow::anyhow;
use armhand::sim::Trajectory;
use std::fs;
use std::io::{Read as _, Write as _};
use std::path::{Path, PathBuf};

/// Largest scenario file accepted, in bytes (the paper's is 6 kB).
pub const MAX_SCENARIO_BYTES: u64 = 1 << 20;
/// Largest data file (`identify`) accepted, in bytes.
pub const MAX_DATA_BYTES: u64 = 256 << 20;

/// Reads an input file: `-` is standard input; anything else must be a regular file of at
/// most `max` bytes (a FIFO, a device such as `/dev/zero` or a folder is refused before
/// anything is read). `what` names the file in messages (`scenario file`).
pub fn read_input(path: &Path, what: &str, max: u64) -> Result<Vec<u8>, Failure> {
    let bad = |m: String| Failure::BadInput(m);
    if path.as_os_str() == "-" {
        let mut buf = Vec::new();
        std::io::stdin()
            .lock()
            .take(max + 1)
            .read_to_end(&mut buf)
            .map_err(|e| bad(format!("cannot read the {what} from standard input: {e}")))?;
        if buf.len() as u64 > max {
            return Err(bad(format!(
                "the {what} on standard input is larger than {max} bytes, the most accepted"
            )));
        }
        return Ok(buf);
    }
    let meta = fs::metadata(path)
        .map_err(|e| bad(format!("cannot read {what} {}: {e}", path.display())))?;
    if !meta.is_file() {
        return Err(bad(format!(
            "{what} {}: not a regular file (a folder, FIFO or device is not read; use `-` for standard input)",
            path.display()
        )));
    }
    if meta.len() > max {
        return Err(bad(format!(
            "{what} {}: {} bytes; at most {max} are accepted",
            path.display(),
            meta.len()
        )));
    }
    let f = fs::File::open(path)
        .map_err(|e| bad(format!("cannot read {what} {}: {e}", path.display())))?;
    let mut buf = Vec::with_capacity(meta.len() as usize);
    f.take(max + 1)
        .read_to_end(&mut buf)
        .map_err(|e| bad(format!("cannot read {what} {}: {e}", path.display())))?;
    if buf.len() as u64 > max {
        return Err(bad(format!(
            "{what} {}: more than {max} bytes, the most accepted",
            path.display()
        )));
    }
    Ok(buf)
}

/// An exclusive advisory lock on an output folder, held until dropped.
#[derive(Debug)]
pub struct FolderLock {
    _dir: fs::File,
    /// Whether the folder was created to be locked (and so may be removed when empty).
    pub created: bool,
}

/// Locks the output folder `dir` (created if absent) for this process. Another process
/// holding it gives a [`Failure::BadInput`] at once, naming the folder.
pub fn lock_folder(dir: &Path) -> Result<FolderLock, Failure> {
    let created = !dir.exists();
    fs::create_dir_all(dir).map_err(|e| {
        Failure::Other(anyhow!(
            "cannot create output folder {}: {e}",
            dir.display()
        ))
    })?;
    // The folder may be swapped by the command that held the lock just before: retry until
    // the locked folder is the one at the path.
    for _ in 0..100 {
        let f = fs::File::open(dir)
            .map_err(|e| Failure::Other(anyhow!("cannot open {}: {e}", dir.display())))?;
        match fs4::FileExt::try_lock(&f) {
            Ok(()) => {}
            Err(fs4::TryLockError::WouldBlock) => {
                return Err(Failure::BadInput(format!(
                    "{} is in use: another armhand command is writing into it (wait for it to                      finish, or choose another --out)",
                    dir.display()
                )))
            }
            Err(fs4::TryLockError::Error(e)) => {
                return Err(Failure::Other(anyhow!("cannot lock {}: {e}", dir.display())))
            }
        }
        if same_file(&f, dir) {
            return Ok(FolderLock { _dir: f, created });
        }
    }
    Err(Failure::Other(anyhow!(
        "cannot lock {}: it keeps being replaced",
        dir.display()
    )))
}

#[cfg(unix)]
fn same_file(f: &fs::File, path: &Path) -> bool {
    use std::os::unix::fs::MetadataExt as _;
    match (f.metadata(), fs::metadata(path)) {
        (Ok(a), Ok(b)) => a.dev() == b.dev() && a.ino() == b.ino(),
        _ => false,
    }
}

#[cfg(not(unix))]
fn same_file(_f: &fs::File, _path: &Path) -> bool {
    true
}

/// The prefix of the temporaries of output folder `out` (siblings in its parent).
fn temp_prefix(out: &Path) -> String {
    let name = out
        .file_name()
        .map_or_else(|| "out".into(), |n| n.to_string_lossy().into_owned());
    format!(".{name}.armhand-")
}

fn parent_of(out: &Path) -> PathBuf {
    match out.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// Removes the temporaries a killed command left beside `out`. Call with the folder locked.
pub fn remove_stale_temporaries(out: &Path) {
    let prefix = temp_prefix(out);
    let Ok(entries) = fs::read_dir(parent_of(out)) else {
        return;
    };
    for e in entries.flatten() {
        let name = e.file_name();
        if name.to_string_lossy().starts_with(&prefix) {
            let p = e.path();
            let _ = if p.is_dir() && !p.is_symlink() {
                fs::remove_dir_all(&p)
            } else {
                fs::remove_file(&p)
            };
        }
    }
    // Temporaries of the per-file commit, inside the folder.
    if let Ok(entries) = fs::read_dir(out) {
        for e in entries.flatten() {
            let n = e.file_name().to_string_lossy().into_owned();
            if n.starts_with('.') && n.ends_with(".tmp") {
                let _ = fs::remove_file(e.path());
            }
        }
    }
}

/// Swaps two paths atomically (both must exist).
#[cfg(any(target_os = "linux", target_os = "android", target_os = "macos"))]
fn exchange(a: &Path, b: &Path) -> std::io::Result<()> {
    use rustix::fs::{renameat_with, RenameFlags, CWD};
    renameat_with(CWD, a, CWD, b, RenameFlags::EXCHANGE).map_err(std::io::Error::from)
}

#[cfg(not(any(target_os = "linux", target_os = "android", target_os = "macos")))]
fn exchange(_a: &Path, _b: &Path) -> std::io::Result<()> {
    Err(std::io::Error::from(std::io::ErrorKind::Unsupported))
}

/// A command's outputs, written into a temporary sibling folder and committed by swapping
/// it with the output folder. Dropped without [`Staging::commit`], it removes itself.
#[derive(Debug)]
pub struct Staging {
    out: PathBuf,
    tmp: PathBuf,
    done: bool,
}

impl Staging {
    /// Starts the outputs of folder `out` (which the caller has locked with
    /// [`lock_folder`]); removes what killed commands left beside it first.
    pub fn new(out: &Path) -> Result<Staging, Failure> {
        remove_stale_temporaries(out);
        let tmp = parent_of(out).join(format!("{}{}.new", temp_prefix(out), std::process::id()));
        let _ = fs::remove_dir_all(&tmp);
        fs::create_dir(&tmp)
            .map_err(|e| Failure::Other(anyhow!("cannot create {}: {e}", tmp.display())))?;
        Ok(Staging {
            out: out.to_path_buf(),
            tmp,
            done: false,
        })
    }

    /// The temporary folder the outputs are written into.
    pub fn path(&self) -> &Path {
        &self.tmp
    }

    /// Writes file `name` of the outputs (flushed to disk).
    pub fn write(&self, name: &str, bytes: &[u8]) -> anyhow::Result<()> {
        let p = self.tmp.join(name);
        let mut f =
            fs::File::create(&p).map_err(|e| anyhow!("cannot write {}: {e}", p.display()))?;
        f.write_all(bytes)
            .and_then(|()| f.sync_all())
            .map_err(|e| anyhow!("cannot write {}: {e}", p.display()))
    }

    /// Makes the staged files the folder's: every other entry of the output folder, except
    /// the names in `drop` (the command's outputs, its journal), is linked into the staged
    /// folder, and the two folders are swapped in one step. The old folder is then removed.
    pub fn commit(mut self, drop: &[&str]) -> anyhow::Result<()> {
        self.commit_with(drop, exchange)
    }

    /// [`Staging::commit`] with the swap given (for tests of a failing swap).
    pub fn commit_with(
        &mut self,
        drop: &[&str],
        swap: impl Fn(&Path, &Path) -> std::io::Result<()>,
    ) -> anyhow::Result<()> {
        if let Ok(entries) = fs::read_dir(&self.out) {
            for e in entries {
                let e = e.map_err(|e| anyhow!("cannot read {}: {e}", self.out.display()))?;
                let name = e.file_name();
                let n = name.to_string_lossy();
                if drop.contains(&n.as_ref()) || self.tmp.join(&name).exists() {
                    continue;
                }
                if n.starts_with('.') && n.ends_with(".tmp") {
                    continue; // a killed per-file commit's temporary
                }
                link_tree(&e.path(), &self.tmp.join(&name))?;
            }
        }
        fs::File::open(&self.tmp).and_then(|d| d.sync_all()).ok();
        if self.out.exists() {
            if let Err(e) = swap(&self.tmp, &self.out) {
                let unsupported = matches!(
                    e.raw_os_error(),
                    Some(22) | Some(38) | Some(95) // EINVAL, ENOSYS, EOPNOTSUPP
                ) || e.kind() == std::io::ErrorKind::Unsupported;
                if !unsupported {
                    return Err(anyhow!(
                        "cannot move the outputs into {}: {e}",
                        self.out.display()
                    ));
                }
                // No atomic swap on this file system: two renames (a kill between them leaves
                // the old folder beside the new one's name; the next command restores it).
                let old = parent_of(&self.out).join(format!(
                    "{}{}.old",
                    temp_prefix(&self.out),
                    std::process::id()
                ));
                fs::rename(&self.out, &old)
                    .map_err(|e| anyhow!("cannot move {} aside: {e}", self.out.display()))?;
                if let Err(e) = fs::rename(&self.tmp, &self.out) {
                    let _ = fs::rename(&old, &self.out);
                    return Err(anyhow!(
                        "cannot move the outputs into {}: {e}",
                        self.out.display()
                    ));
                }
                self.done = true;
                let _ = fs::remove_dir_all(&old);
                return Ok(());
            }
        } else {
            fs::rename(&self.tmp, &self.out)
                .map_err(|e| anyhow!("cannot move the outputs into {}: {e}", self.out.display()))?;
        }
        self.done = true;
        // The old folder now has the temporary name.
        let _ = fs::remove_dir_all(&self.tmp);
        if let Ok(d) = fs::File::open(parent_of(&self.out)) {
            let _ = d.sync_all();
        }
        Ok(())
    }
}

impl Drop for Staging {
    fn drop(&mut self) {
        if !self.done {
            let _ = fs::remove_dir_all(&self.tmp);
        }
    }
}

/// Hard-links a file (or a folder's files, recursively) from `from` to `to`; copies when a
/// link is impossible.
fn link_tree(from: &Path, to: &Path) -> anyhow::Result<()> {
    let meta =
        fs::symlink_metadata(from).map_err(|e| anyhow!("cannot read {}: {e}", from.display()))?;
    if meta.is_dir() {
        fs::create_dir(to).map_err(|e| anyhow!("cannot create {}: {e}", to.display()))?;
        for e in fs::read_dir(from).map_err(|e| anyhow!("cannot read {}: {e}", from.display()))? {
            let e = e.map_err(|e| anyhow!("cannot read {}: {e}", from.display()))?;
            link_tree(&e.path(), &to.join(e.file_name()))?;
        }
        Ok(())
    } else if meta.file_type().is_symlink() {
        let target =
            fs::read_link(from).map_err(|e| anyhow!("cannot read {}: {e}", from.display()))?;
        #[cfg(unix)]
        std::os::unix::fs::symlink(target, to)
            .map_err(|e| anyhow!("cannot create {}: {e}", to.display()))?;
        #[cfg(not(unix))]
        let _ = target;
        Ok(())
    } else {
        if fs::hard_link(from, to).is_err() {
            fs::copy(from, to).map_err(|e| anyhow!("cannot copy {}: {e}", from.display()))?;
        }
        Ok(())
    }
}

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

    /// Writes every file into the output folder `dir` as one swap of the folder (see
    /// [`Staging`]), holding the folder's lock; `replaced` are the names of the command's
    /// outputs (an old one not in this set is removed).
    pub fn commit_folder(&self, dir: &Path, replaced: &[&str]) -> Result<(), Failure> {
        let lock = lock_folder(dir)?;
        let result = (|| -> Result<(), Failure> {
            let stage = Staging::new(dir)?;
            for (name, bytes) in &self.files {
                stage.write(name, bytes)?;
            }
            stage.commit(replaced)?;
            Ok(())
        })();
        if result.is_err() && lock.created {
            let _ = fs::remove_dir(dir);
        }
        result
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

    /// A swap that fails leaves every old file and no temporary; a later commit removes
    /// what a killed one left, and keeps the folder's other files.
    #[test]
    fn failed_swap_keeps_every_old_file_and_leaves_no_temporary() {
        let parent = tempfile::tempdir().unwrap();
        let out = parent.path().join("o");
        fs::create_dir(&out).unwrap();
        fs::write(out.join("a.txt"), "old a").unwrap();
        fs::write(out.join("b.txt"), "old b").unwrap();
        fs::write(out.join("mine.txt"), "mine").unwrap();
        let _lock = lock_folder(&out).unwrap();
        let mut stage = Staging::new(&out).unwrap();
        stage.write("a.txt", b"new a").unwrap();
        stage.write("b.txt", b"new b").unwrap();
        let e = stage
            .commit_with(&["a.txt", "b.txt"], |_, _| {
                Err(std::io::Error::from_raw_os_error(30)) // EROFS
            })
            .unwrap_err();
        assert!(e.to_string().contains("cannot move"), "{e}");
        drop(stage);
        assert_eq!(fs::read_to_string(out.join("a.txt")).unwrap(), "old a");
        assert_eq!(fs::read_to_string(out.join("b.txt")).unwrap(), "old b");
        let names: Vec<_> = fs::read_dir(parent.path()).unwrap().flatten().collect();
        assert_eq!(names.len(), 1, "{names:?}");

        // A killed command's temporary beside the folder is removed by the next one.
        fs::create_dir(parent.path().join(".o.armhand-1.new")).unwrap();
        let stage = Staging::new(&out).unwrap();
        stage.write("a.txt", b"new a").unwrap();
        stage.commit(&["a.txt", "b.txt"]).unwrap();
        assert_eq!(fs::read_to_string(out.join("a.txt")).unwrap(), "new a");
        assert!(!out.join("b.txt").exists());
        assert_eq!(fs::read_to_string(out.join("mine.txt")).unwrap(), "mine");
        let names: Vec<_> = fs::read_dir(parent.path()).unwrap().flatten().collect();
        assert_eq!(names.len(), 1, "{names:?}");
    }

    #[test]
    fn a_locked_folder_is_refused() {
        let parent = tempfile::tempdir().unwrap();
        let out = parent.path().join("o");
        let first = lock_folder(&out).unwrap();
        assert!(matches!(lock_folder(&out), Err(Failure::BadInput(_))));
        drop(first);
        assert!(lock_folder(&out).is_ok());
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
