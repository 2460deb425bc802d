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
//! - [`out_folder`]: where an output folder is, checked before any work: a symbolic link is
//!   followed, a file system root (or a mount point) and a folder that holds the working
//!   folder are refused, and the working folder itself is written in place (its outputs
//!   staged in a hidden folder inside it and moved into place, a commit that the next
//!   command finishes if a kill interrupts it), so that nothing else in it is linked or
//!   copied and the user's shell keeps its folder.
//! - [`read_input`], [`open_input`], [`read_text`], [`read_line`]: every file a command reads
//!   is read only when it is a regular file (or `-`, standard input) no larger than a bound
//!   ([`MAX_SCENARIO_BYTES`], [`MAX_DATA_BYTES`]; a table read line by line: lines of at most
//!   [`MAX_LINE_BYTES`]), checked before reading; a FIFO is never opened for reading.
//! - [`OutputSet`]: a few files written into a folder together (used for single files such
//!   as `synth --out` and `identify --write`): temporaries renamed into place.

use crate::Failure;
use anyhow::anyhow;
use armhand::simulation::Trajectory;
use armhand_formats::run_csv::RunColumns;
use std::fs;
use std::io::{Read as _, Write as _};
use std::path::{Path, PathBuf};

/// Largest scenario file accepted, in bytes (the paper's is 6 kB).
pub const MAX_SCENARIO_BYTES: u64 = 1 << 20;
/// Largest data file (`identify`) accepted, in bytes; also every file read whole (a
/// summary, a check or compare report, a run's `run.csv` for `report`).
pub const MAX_DATA_BYTES: u64 = 256 << 20;
/// Longest line accepted in a table or journal read line by line (`samples.csv`,
/// `journal.csv`, `journal.jsonl`), in bytes; such files have no bound on their length.
pub const MAX_LINE_BYTES: usize = 1 << 20;
/// Largest `samples.parquet` accepted, in bytes (its footer and pages are read as needed).
pub const MAX_PARQUET_BYTES: u64 = 64 << 30;

/// Opens an input file for reading when it is a regular file of at most `max` bytes (the
/// link followed): a FIFO, a device such as `/dev/zero`, a folder is refused before it is
/// opened for reading (and the file is opened without blocking, so that one swapped in
/// meanwhile cannot hang the command). `what` names the file in messages.
pub fn open_input(path: &Path, what: &str, max: u64) -> Result<fs::File, Failure> {
    let bad = |m: String| Failure::BadInput(m);
    let meta = fs::metadata(path)
        .map_err(|e| bad(format!("cannot read {what} {}: {e}", path.display())))?;
    let not_regular = || {
        bad(format!(
            "{what} {}: not a regular file (a folder, FIFO or device is not read)",
            path.display()
        ))
    };
    if !meta.is_file() {
        return Err(not_regular());
    }
    if meta.len() > max {
        return Err(bad(format!(
            "{what} {}: {} bytes; at most {max} are accepted",
            path.display(),
            meta.len()
        )));
    }
    let mut opts = fs::OpenOptions::new();
    opts.read(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt as _;
        opts.custom_flags(rustix::fs::OFlags::NONBLOCK.bits() as i32);
    }
    let f = opts
        .open(path)
        .map_err(|e| bad(format!("cannot read {what} {}: {e}", path.display())))?;
    match f.metadata() {
        Ok(m) if m.is_file() => Ok(f),
        Ok(_) => Err(not_regular()),
        Err(e) => Err(bad(format!("cannot read {what} {}: {e}", path.display()))),
    }
}

/// Reads a whole input file as UTF-8 text through [`open_input`]: a missing file, one that
/// is not regular, too large or not text is bad input naming it.
pub fn read_text(path: &Path, what: &str, max: u64) -> Result<String, Failure> {
    let f = open_input(path, what, max)?;
    let mut buf = Vec::new();
    f.take(max + 1)
        .read_to_end(&mut buf)
        .map_err(|e| Failure::BadInput(format!("cannot read {what} {}: {e}", path.display())))?;
    if buf.len() as u64 > max {
        return Err(Failure::BadInput(format!(
            "{what} {}: more than {max} bytes, the most accepted",
            path.display()
        )));
    }
    String::from_utf8(buf).map_err(|e| {
        Failure::BadInput(format!(
            "{what} {}: not UTF-8 text (byte {} is not): not a file armhand wrote",
            path.display(),
            e.utf8_error().valid_up_to()
        ))
    })
}

/// Reads one line (with its `\n`, if any) into `buf`, at most [`MAX_LINE_BYTES`]: returns
/// its length (0 at the end); a longer line is an `InvalidData` error.
pub fn read_line<R: std::io::BufRead>(r: &mut R, buf: &mut Vec<u8>) -> std::io::Result<usize> {
    use std::io::BufRead as _;
    buf.clear();
    let n = std::io::Read::take(&mut *r, MAX_LINE_BYTES as u64 + 1).read_until(b'\n', buf)?;
    if n > MAX_LINE_BYTES {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!("a line longer than {MAX_LINE_BYTES} bytes"),
        ));
    }
    Ok(n)
}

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
    let f = open_input(path, what, max).map_err(|e| match e {
        Failure::BadInput(m) if m.ends_with("is not read)") => {
            Failure::BadInput(m.replace("is not read)", "is not read; use `-` for standard input)"))
        }
        e => e,
    })?;
    let len = f.metadata().map_or(0, |m| m.len());
    let mut buf = Vec::with_capacity(len.min(max) as usize);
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

/// An output folder, resolved ([`out_folder`]).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct OutFolder {
    /// The folder's absolute path, symbolic links resolved.
    pub path: PathBuf,
    /// Whether it is the working folder: its outputs are moved into it in place rather
    /// than the folder being swapped (which would link in everything else it holds and
    /// leave the user's shell in a removed folder).
    pub in_place: bool,
}

/// Resolves and checks an output folder before any work: a symbolic link (at the folder or
/// on its way) is followed; refused (bad input, naming the folder) are a file system root
/// or mount point (it cannot be swapped, and everything below it would be linked in), a
/// folder that holds the working folder (the same), a path that is a file, and a link to
/// nothing. The working folder itself is written in place.
pub fn out_folder(out: &Path) -> Result<OutFolder, Failure> {
    let bad = |m: String| Failure::BadInput(m);
    let cwd = std::env::current_dir()
        .map_err(|e| Failure::Other(anyhow!("cannot read the working folder: {e}")))?;
    let cwd = fs::canonicalize(&cwd).unwrap_or(cwd);
    let abs = if out.is_absolute() {
        out.to_path_buf()
    } else {
        cwd.join(out)
    };
    if fs::symlink_metadata(&abs).is_ok() && fs::metadata(&abs).is_err() {
        return Err(bad(format!(
            "--out {}: a symbolic link to nothing (make its target, or choose another --out)",
            out.display()
        )));
    }
    // The deepest part of the path that exists, with its links resolved, and the rest.
    let mut existing = abs.clone();
    let mut rest: Vec<std::ffi::OsString> = Vec::new();
    let resolved = loop {
        match fs::canonicalize(&existing) {
            Ok(p) => break p,
            Err(_) => match (existing.file_name(), existing.parent()) {
                (Some(n), Some(parent)) => {
                    rest.push(n.to_os_string());
                    existing = parent.to_path_buf();
                }
                _ => break existing.clone(),
            },
        }
    };
    let mut path = resolved;
    for n in rest.iter().rev() {
        if n == ".." {
            path.pop();
        } else if n != "." {
            path.push(n);
        }
    }
    if let Ok(m) = fs::metadata(&path) {
        if !m.is_dir() {
            return Err(bad(format!(
                "--out {}: not a folder (it is a file; choose a folder)",
                out.display()
            )));
        }
    }
    let root = |why: &str| {
        bad(format!(
            "--out {}: {} is {why}; outputs are written all or none by swapping the folder, \
             which would take everything below it: choose a folder inside it",
            out.display(),
            path.display()
        ))
    };
    let Some(parent) = path.parent().map(Path::to_path_buf) else {
        return Err(root("a file system root"));
    };
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt as _;
        if let (Ok(a), Ok(b)) = (fs::metadata(&path), fs::metadata(&parent)) {
            if a.dev() != b.dev() || a.ino() == b.ino() {
                return Err(root("the root of a file system (a mount point)"));
            }
        }
    }
    if cwd != path && cwd.starts_with(&path) {
        return Err(bad(format!(
            "--out {}: {} holds the working folder {}; outputs are written all or none by \
             swapping the folder, which would take everything below it: choose the working \
             folder itself (--out .) or a folder beside it",
            out.display(),
            path.display(),
            cwd.display()
        )));
    }
    Ok(OutFolder {
        in_place: path == cwd,
        path,
    })
}

/// An exclusive advisory lock on an output folder, held until dropped.
#[derive(Debug)]
pub struct FolderLock {
    _dir: fs::File,
    /// Whether the folder was created to be locked (and so may be removed when empty).
    pub created: bool,
    /// The folder, resolved.
    pub folder: OutFolder,
}

/// Locks the output folder `dir` (checked by [`out_folder`], created if absent) for this
/// process. Another process holding it gives a [`Failure::BadInput`] at once, naming the
/// folder. With the lock held, what killed commands left is cleaned up, and a commit in
/// place that a kill interrupted is finished first, so that what the folder holds is one
/// command's whole outputs.
pub fn lock_folder(dir: &Path) -> Result<FolderLock, Failure> {
    let folder = out_folder(dir)?;
    let path = &folder.path;
    let created = !path.exists();
    fs::create_dir_all(path).map_err(|e| {
        Failure::Other(anyhow!(
            "cannot create output folder {}: {e}",
            dir.display()
        ))
    })?;
    // The folder may be swapped by the command that held the lock just before: retry until
    // the locked folder is the one at the path.
    for _ in 0..100 {
        let f = fs::File::open(path)
            .map_err(|e| Failure::Other(anyhow!("cannot open {}: {e}", dir.display())))?;
        match fs4::FileExt::try_lock(&f) {
            Ok(()) => {}
            Err(fs4::TryLockError::WouldBlock) => {
                return Err(Failure::BadInput(format!(
                    "{} is in use: another armhand command is writing into it or reading it \
                     (wait for it to finish, or choose another --out)",
                    dir.display()
                )))
            }
            Err(fs4::TryLockError::Error(e)) => {
                return Err(Failure::Other(anyhow!(
                    "cannot lock {}: {e}",
                    dir.display()
                )))
            }
        }
        if same_file(&f, path) {
            remove_stale_temporaries(dir);
            return Ok(FolderLock {
                _dir: f,
                created,
                folder,
            });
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

/// The prefix of the staged outputs of a commit in place (inside the output folder).
const IN_PLACE_PREFIX: &str = ".armhand-";
/// The file that marks a staged folder in place as complete: what to move and remove.
const COMMIT_MARKER: &str = ".commit";

fn parent_of(out: &Path) -> PathBuf {
    match out.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// The resolved path of `out` (itself when it cannot be resolved: the caller's error
/// then names it).
fn resolved(out: &Path) -> OutFolder {
    out_folder(out).unwrap_or_else(|_| OutFolder {
        path: out.to_path_buf(),
        in_place: false,
    })
}

/// Removes the temporaries a killed command left beside `out` and inside it, and finishes
/// a commit in place that a kill interrupted after it was complete. Call with the folder
/// locked.
pub fn remove_stale_temporaries(out: &Path) {
    let out = resolved(out).path;
    // Commits in place, inside the folder: finished when marked complete, else removed.
    if let Ok(entries) = fs::read_dir(&out) {
        for e in entries.flatten() {
            let n = e.file_name().to_string_lossy().into_owned();
            let p = e.path();
            if n.starts_with(IN_PLACE_PREFIX) && n.ends_with(".new") && p.is_dir() {
                if p.join(COMMIT_MARKER).is_file() {
                    let _ = roll_forward(&out, &p);
                }
                let _ = fs::remove_dir_all(&p);
            }
        }
    }
    let prefix = temp_prefix(&out);
    if let Ok(entries) = fs::read_dir(parent_of(&out)) {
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
    }
    // Temporaries of the per-file commit, inside the folder.
    if let Ok(entries) = fs::read_dir(&out) {
        for e in entries.flatten() {
            let n = e.file_name().to_string_lossy().into_owned();
            if n.starts_with('.') && n.ends_with(".tmp") {
                let _ = fs::remove_file(e.path());
            }
        }
    }
}

/// Finishes a commit in place: every `put NAME` of the staged folder's marker moves
/// `staged/NAME` over `out/NAME` (if still staged), every `remove NAME` removes `out/NAME`.
/// Each step can be repeated, so a kill during it is finished by the next command.
fn roll_forward(out: &Path, staged: &Path) -> std::io::Result<()> {
    let marker = fs::read_to_string(staged.join(COMMIT_MARKER))?;
    for line in marker.lines() {
        if let Some(name) = line.strip_prefix("put ") {
            let from = staged.join(name);
            if fs::symlink_metadata(&from).is_err() {
                continue; // moved before the kill
            }
            let to = out.join(name);
            if let Ok(m) = fs::symlink_metadata(&to) {
                if m.is_dir() {
                    fs::remove_dir_all(&to)?;
                }
            }
            fs::rename(&from, &to)?;
        } else if let Some(name) = line.strip_prefix("remove ") {
            let p = out.join(name);
            match fs::symlink_metadata(&p) {
                Ok(m) if m.is_dir() => fs::remove_dir_all(&p)?,
                Ok(_) => fs::remove_file(&p)?,
                Err(_) => {}
            }
        }
    }
    if let Ok(d) = fs::File::open(out) {
        let _ = d.sync_all();
    }
    fs::remove_dir_all(staged)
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
    in_place: bool,
    done: bool,
}

impl Staging {
    /// Starts the outputs of folder `out` (which the caller has locked with
    /// [`lock_folder`]); removes what killed commands left beside it first. The outputs of
    /// the working folder are staged inside it (see [`out_folder`]).
    pub fn new(out: &Path) -> Result<Staging, Failure> {
        remove_stale_temporaries(out);
        let OutFolder { path, in_place } = out_folder(out)?;
        let tmp = if in_place {
            path.join(format!("{IN_PLACE_PREFIX}{}.new", std::process::id()))
        } else {
            parent_of(&path).join(format!("{}{}.new", temp_prefix(&path), std::process::id()))
        };
        let _ = fs::remove_dir_all(&tmp);
        fs::create_dir(&tmp)
            .map_err(|e| Failure::Other(anyhow!("cannot create {}: {e}", tmp.display())))?;
        Ok(Staging {
            out: path,
            tmp,
            in_place,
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
        let fail = |e: std::io::Error| anyhow!("cannot write {}: {e}", self.describe(name));
        let mut f = fs::File::create(&p).map_err(fail)?;
        f.write_all(bytes).and_then(|()| f.sync_all()).map_err(fail)
    }

    /// Output `name` as a message names it: its place in the output folder, and where it is
    /// staged.
    pub fn describe(&self, name: &str) -> String {
        format!(
            "{} (staged in {})",
            self.out.join(name).display(),
            self.tmp.display()
        )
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
        if self.in_place {
            return self.commit_in_place(drop);
        }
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
                if n.starts_with(IN_PLACE_PREFIX) && n.ends_with(".new") {
                    continue; // a killed commit in place (removed when locked)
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

impl Staging {
    /// The commit of the working folder: the staged folder (inside it) is marked complete
    /// with what to move and what to remove, and then rolled forward
    /// ([`roll_forward`]); a kill after the mark is finished by the next command that locks
    /// the folder, a kill before it leaves every old file.
    fn commit_in_place(&mut self, drop: &[&str]) -> anyhow::Result<()> {
        let mut staged: Vec<String> = fs::read_dir(&self.tmp)
            .map_err(|e| anyhow!("cannot read {}: {e}", self.tmp.display()))?
            .flatten()
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .collect();
        staged.sort();
        let mut marker = String::new();
        for n in &staged {
            marker.push_str(&format!("put {n}\n"));
        }
        for n in drop.iter().filter(|n| !staged.iter().any(|s| s == *n)) {
            marker.push_str(&format!("remove {n}\n"));
        }
        self.write(COMMIT_MARKER, marker.as_bytes())?;
        fs::File::open(&self.tmp).and_then(|d| d.sync_all()).ok();
        self.done = true;
        roll_forward(&self.out, &self.tmp)
            .map_err(|e| anyhow!("cannot move the outputs into {}: {e}", self.out.display()))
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
        let result = self.commit_locked(dir, replaced);
        if result.is_err() && lock.created {
            let _ = fs::remove_dir(dir);
        }
        result
    }

    /// [`OutputSet::commit_folder`] into a folder the caller has locked ([`lock_folder`]).
    pub fn commit_locked(&self, dir: &Path, replaced: &[&str]) -> Result<(), Failure> {
        let stage = Staging::new(dir)?;
        for (name, bytes) in &self.files {
            stage.write(name, bytes)?;
        }
        stage.commit(replaced)?;
        Ok(())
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
    RunColumns::new(fingers).header()
}

/// `run.csv`: the header and one row per `every`-th recorded sample (the last sample is
/// always included), through the columns' schema ([`RunColumns`]). Numbers are written in
/// their shortest round-trip form (`ryu`), so the same run gives the same bytes.
pub fn csv(traj: &Trajectory, every: usize) -> String {
    let columns = RunColumns::new(traj.force.len());
    let n = traj.len();
    let every = every.max(1);
    let mut out = String::with_capacity(n / every * columns.columns().len() * 12 + 256);
    out.push_str(&columns.header());
    out.push('\n');
    for k in (0..n).filter(|&k| k % every == 0 || k + 1 == n) {
        out.push_str(&columns.format_trajectory_row(traj, k));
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
