//! How much memory this process may still use, and allocation that fails
//! with a sentence instead of an abort.
//!
//! Three limits apply on Linux, and the least of them binds:
//! - MemAvailable (/proc/meminfo): what the machine can give without swapping;
//! - the cgroup's limit less what it has charged (v2: memory.max −
//!   memory.current; v1: memory.limit_in_bytes − memory.usage_in_bytes), at
//!   the process's cgroup and every one above it, with reclaimable page
//!   cache (memory.stat's inactive file pages) not counted as used. A
//!   container or a CI runner has one; past it the kernel kills the process
//!   with nothing said, so only an estimate made beforehand can speak;
//! - RLIMIT_AS (`ulimit -v`) less the address space already mapped. Past it
//!   an allocation returns null, which Rust's `Vec` turns into an abort.
//!
//! Sizes that come from files or the command line are estimated against
//! [`Limits::allowance`] before anything of that size is allocated
//! ([`check`]); the large allocations themselves are fallible
//! ([`try_vec`], [`try_filled`], [`try_collect`]); and the binary's
//! allocator ([`Backstop`]) turns any other failed allocation into one
//! sentence and exit status 1.
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::path::{Path, PathBuf};

/// A cgroup's limit at or above this is no limit (v1 writes 2^63 rounded
/// down to a page for "unlimited").
const NO_CGROUP_LIMIT: u64 = 1 << 62;

/// The limits on this process's memory, as read from /proc and /sys.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Limits {
    /// MemAvailable, in bytes.
    pub available: Option<u64>,
    /// The cgroup (this process's or one above it) with the least headroom,
    /// where one has a memory limit.
    pub cgroup: Option<CgroupLimit>,
    /// RLIMIT_AS's soft limit, where one is set.
    pub address_space: Option<AddressSpace>,
}

#[derive(Clone, Debug, PartialEq)]
pub struct CgroupLimit {
    /// 1 or 2.
    pub version: u8,
    /// The cgroup's directory, as the process sees it.
    pub dir: PathBuf,
    pub limit: u64,
    /// Charged to the cgroup, less its inactive (reclaimable) file pages.
    pub used: u64,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AddressSpace {
    pub limit: u64,
    /// VmSize: the address space mapped now.
    pub in_use: u64,
}

impl Limits {
    /// This process's limits now.
    pub fn read() -> Limits {
        Limits::read_under(Path::new("/"))
    }

    /// The limits as the files under `root` state them: `root` stands for
    /// `/` (proc/meminfo, proc/self/{cgroup,mountinfo,limits,status} and the
    /// cgroup mounts mountinfo names). Tests point it at a fake tree.
    pub fn read_under(root: &Path) -> Limits {
        let read = |rel: &str| std::fs::read_to_string(root.join(rel)).ok();
        let available = read("proc/meminfo").and_then(|t| kib_field(&t, "MemAvailable:"));
        let address_space = read("proc/self/limits").and_then(|t| address_space_limit(&t)).map(|limit| AddressSpace {
            limit,
            in_use: read("proc/self/status").and_then(|t| kib_field(&t, "VmSize:")).unwrap_or(0),
        });
        let cgroup = match (read("proc/self/cgroup"), read("proc/self/mountinfo")) {
            (Some(cgroups), Some(mounts)) => cgroup_limit(root, &cgroups, &mounts),
            _ => None,
        };
        Limits { available, cgroup, address_space }
    }

    /// The most this process may still allocate: the least headroom of the
    /// three limits (None where none could be read).
    pub fn allowance(&self) -> Option<u64> {
        self.bounds().map(|(bytes, _)| bytes).min()
    }

    /// Each limit's headroom, and how a sentence names it.
    fn bounds(&self) -> impl Iterator<Item = (u64, String)> + '_ {
        let available = self.available.map(|a| (a, "the memory available on this machine".to_string()));
        let cgroup = self.cgroup.as_ref().map(|c| {
            let file = if c.version == 2 { "memory.max" } else { "memory.limit_in_bytes" };
            (
                c.limit.saturating_sub(c.used),
                format!("the {} limit of its cgroup's {file}, less {} in use", size(c.limit), size(c.used)),
            )
        });
        let address = self.address_space.map(|a| {
            (
                a.limit.saturating_sub(a.in_use),
                format!("its {} address-space limit (ulimit -v), less {} mapped", size(a.limit), size(a.in_use)),
            )
        });
        available.into_iter().chain(cgroup).chain(address)
    }

    /// "this process may use 7.52 GB (its 8.19 GB address-space limit
    /// (ulimit -v), less 671 MB mapped)", or that the limit is unknown.
    pub fn may_use(&self) -> String {
        match self.bounds().min_by_key(|(bytes, _)| *bytes) {
            Some((bytes, why)) => format!("this process may use {} ({why})", size(bytes)),
            None => "this process's memory limit could not be read".to_string(),
        }
    }

    /// Every limit, for `vplab info`: one line.
    pub fn describe(&self) -> String {
        let available = self.available.map_or("unknown".to_string(), size);
        let cgroup = match &self.cgroup {
            Some(c) => format!("{} (cgroup v{} {}), {} in use", size(c.limit), c.version, c.dir.display(), size(c.used)),
            None => "none".to_string(),
        };
        let address = match self.address_space {
            Some(a) => format!("{} (ulimit -v), {} mapped", size(a.limit), size(a.in_use)),
            None => "none".to_string(),
        };
        format!("memory: {}; available {available}; cgroup limit {cgroup}; address-space limit {address}", self.may_use())
    }
}

/// `what` needs about `bytes`: Ok where that fits what this process may
/// use (or where no limit could be read), else the refusal:
/// "{what} needs about N GB; this process may use M GB (…)".
pub fn check(what: &str, bytes: u64) -> Result<(), Refused> {
    check_against(&Limits::read(), what, bytes)
}

/// `check` against `limits` read before (tests read them from a fake tree).
pub fn check_against(limits: &Limits, what: &str, bytes: u64) -> Result<(), Refused> {
    match limits.allowance() {
        Some(allowed) if bytes > allowed => Err(Refused(format!("{what} needs about {}; {}", size(bytes), limits.may_use()))),
        _ => Ok(()),
    }
}

/// A refused or failed allocation, as one sentence.
#[derive(Debug, Clone, PartialEq)]
pub struct Refused(pub String);

impl std::fmt::Display for Refused {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl From<Refused> for crate::Error {
    fn from(r: Refused) -> Self {
        crate::Error::Memory(r.0)
    }
}

/// Bytes as GB to three figures from 1 GB up ("8.24 GB", "12.5 GB"), else
/// as whole MB: enough figures that a need and a limit that differ do not
/// read the same.
pub fn size(bytes: u64) -> String {
    if bytes >= 1_000_000_000 {
        format!("{} GB", gb(bytes))
    } else {
        format!("{} MB", (bytes as f64 / 1e6).ceil() as u64)
    }
}

fn gb(bytes: u64) -> String {
    let g = bytes as f64 / 1e9;
    match g {
        _ if g < 10.0 => format!("{g:.2}"),
        _ if g < 100.0 => format!("{g:.1}"),
        _ => format!("{g:.0}"),
    }
}

thread_local! {
    /// Set while this thread makes a fallible allocation, so that the
    /// [`Backstop`] lets its failure return to the caller.
    static FALLIBLE: Cell<bool> = const { Cell::new(false) };
}

/// Runs `f` (which allocates with `try_reserve`) with the backstop off.
fn fallibly<R>(f: impl FnOnce() -> R) -> R {
    let was = FALLIBLE.with(|c| c.replace(true));
    let r = f();
    FALLIBLE.with(|c| c.set(was));
    r
}

fn failed<T>(what: &str, n: usize) -> Refused {
    let bytes = (n as u64).saturating_mul(std::mem::size_of::<T>() as u64);
    Refused(format!("allocating {} for {what} failed: out of memory; {}", size(bytes), Limits::read().may_use()))
}

/// An empty vector with room for `n` elements, or the sentence saying the
/// memory for `what` could not be had.
pub fn try_vec<T>(n: usize, what: &str) -> Result<Vec<T>, Refused> {
    let mut v = Vec::new();
    match fallibly(|| v.try_reserve_exact(n)) {
        Ok(()) => Ok(v),
        Err(_) => Err(failed::<T>(what, n)),
    }
}

/// `n` copies of `value`, fallibly.
pub fn try_filled<T: Clone>(n: usize, value: T, what: &str) -> Result<Vec<T>, Refused> {
    let mut v = try_vec(n, what)?;
    v.resize(n, value);
    Ok(v)
}

/// The items of `iter`, of which there are `n` (a bound: more grow the
/// vector infallibly), fallibly.
pub fn try_collect<T>(n: usize, iter: impl IntoIterator<Item = T>, what: &str) -> Result<Vec<T>, Refused> {
    let mut v = try_vec(n, what)?;
    v.extend(iter);
    Ok(v)
}

/// Room for `extra` more elements in `v` (growing as `Vec` does, where it
/// must grow), fallibly.
pub fn try_reserve<T>(v: &mut Vec<T>, extra: usize, what: &str) -> Result<(), Refused> {
    fallibly(|| v.try_reserve(extra)).map_err(|_| failed::<T>(what, v.len() + extra))
}

/// The binary's global allocator: the system's, except that an allocation
/// that fails outside [`try_vec`] and its kin ends the process with one
/// sentence on stderr and exit status 1, not Rust's abort. It can allocate
/// nothing itself, so it says the limit from getrlimit, not the files.
pub struct Backstop;

// SAFETY: every call is forwarded to System with the same arguments; only a
// null result is acted on.
unsafe impl GlobalAlloc for Backstop {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        // SAFETY: the caller's contract, forwarded.
        unsafe { on_null(System.alloc(layout), layout.size()) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        // SAFETY: as alloc.
        unsafe { on_null(System.alloc_zeroed(layout), layout.size()) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: as alloc.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        // SAFETY: as alloc.
        unsafe { on_null(System.realloc(ptr, layout, new_size), new_size) }
    }
}

fn on_null(p: *mut u8, size: usize) -> *mut u8 {
    if p.is_null() && !FALLIBLE.with(Cell::get) {
        out_of_memory(size);
    }
    p
}

/// Writes the sentence with a stack buffer (the heap is what failed) and
/// exits without unwinding or running destructors, which could allocate.
fn out_of_memory(size: usize) -> ! {
    use std::fmt::Write;
    struct Line {
        buf: [u8; 400],
        len: usize,
    }
    impl Write for Line {
        fn write_str(&mut self, s: &str) -> std::fmt::Result {
            let n = s.len().min(self.buf.len() - self.len);
            self.buf[self.len..self.len + n].copy_from_slice(&s.as_bytes()[..n]);
            self.len += n;
            Ok(())
        }
    }
    let mut line = Line { buf: [0; 400], len: 0 };
    let mut limit = libc::rlimit { rlim_cur: 0, rlim_max: 0 };
    // SAFETY: getrlimit writes one rlimit into a valid pointer.
    let limited = unsafe { libc::getrlimit(libc::RLIMIT_AS, &mut limit) } == 0 && limit.rlim_cur != libc::RLIM_INFINITY;
    let mb = (size as u64).div_ceil(1_000_000);
    let _ = if limited {
        writeln!(
            line,
            "vplab: out of memory: allocating {mb} MB failed under this process's {} MB address-space limit (ulimit -v); a smaller scene, image or VPL count needs less",
            limit.rlim_cur / 1_000_000
        )
    } else {
        writeln!(
            line,
            "vplab: out of memory: allocating {mb} MB failed (no address-space limit is set, so this machine's memory is exhausted); a smaller scene, image or VPL count needs less"
        )
    };
    // SAFETY: write and _exit are async-signal-safe and allocate nothing;
    // the buffer is valid for `len` bytes.
    unsafe {
        libc::write(2, line.buf.as_ptr().cast(), line.len);
        libc::_exit(1)
    }
}

/// A "Key:   N kB" line of /proc/meminfo or /proc/self/status, in bytes.
fn kib_field(text: &str, key: &str) -> Option<u64> {
    let line = text.lines().find(|l| l.starts_with(key))?;
    let kib: u64 = line[key.len()..].split_whitespace().next()?.parse().ok()?;
    Some(kib * 1024)
}

/// The soft limit of /proc/self/limits' "Max address space" line (None
/// where it is unlimited).
fn address_space_limit(limits: &str) -> Option<u64> {
    let line = limits.lines().find_map(|l| l.strip_prefix("Max address space"))?;
    line.split_whitespace().next()?.parse().ok()
}

/// The cgroup with the least memory headroom among this process's (v2, and
/// v1's memory controller) and those above it, from /proc/self/cgroup and
/// the mounts /proc/self/mountinfo lists.
fn cgroup_limit(root: &Path, cgroups: &str, mounts: &str) -> Option<CgroupLimit> {
    let mut best: Option<CgroupLimit> = None;
    for line in cgroups.lines() {
        let mut parts = line.splitn(3, ':');
        let (id, controllers, path) = (parts.next()?, parts.next()?, parts.next()?);
        let version = if id == "0" && controllers.is_empty() {
            2
        } else if controllers.split(',').any(|c| c == "memory") {
            1
        } else {
            continue;
        };
        let Some((mount_root, mount_point)) = cgroup_mount(mounts, version) else { continue };
        // The cgroup's directory under the mount; a path outside the
        // mount's root (another namespace's view) is read at the mount.
        let relative = match path.strip_prefix(mount_root.trim_end_matches('/')) {
            Some(rest) if mount_root == "/" || rest.is_empty() || rest.starts_with('/') => rest,
            _ => "",
        };
        let top = root.join(mount_point.trim_start_matches('/'));
        let mut dir = top.join(relative.trim_start_matches('/'));
        loop {
            if let Some(c) = cgroup_level(&dir, version) {
                let shown = Path::new("/").join(dir.strip_prefix(root).unwrap_or(&dir));
                let c = CgroupLimit { dir: shown, ..c };
                if best.as_ref().is_none_or(|b| c.limit.saturating_sub(c.used) < b.limit.saturating_sub(b.used)) {
                    best = Some(c);
                }
            }
            if dir == top || !dir.pop() || !dir.starts_with(&top) {
                break;
            }
        }
    }
    best
}

/// (root, mount point) of the cgroup v2 mount, or of v1's memory controller.
fn cgroup_mount(mounts: &str, version: u8) -> Option<(&str, &str)> {
    mounts.lines().find_map(|line| {
        let (left, right) = line.split_once(" - ")?;
        let fields: Vec<&str> = left.split(' ').collect();
        let mut right = right.split(' ');
        let (fstype, _source, options) = (right.next()?, right.next()?, right.next().unwrap_or(""));
        let ours = match version {
            2 => fstype == "cgroup2",
            _ => fstype == "cgroup" && options.split(',').any(|o| o == "memory"),
        };
        (ours && fields.len() >= 5).then(|| (fields[3], fields[4]))
    })
}

/// One cgroup directory's limit and use, where it has a limit.
fn cgroup_level(dir: &Path, version: u8) -> Option<CgroupLimit> {
    let read = |f: &str| std::fs::read_to_string(dir.join(f)).ok();
    let (limit_file, usage_file, inactive_key) = match version {
        2 => ("memory.max", "memory.current", "inactive_file"),
        _ => ("memory.limit_in_bytes", "memory.usage_in_bytes", "total_inactive_file"),
    };
    let limit: u64 = read(limit_file)?.trim().parse().ok()?; // "max": no limit
    if limit >= NO_CGROUP_LIMIT {
        return None;
    }
    let usage: u64 = read(usage_file).and_then(|t| t.trim().parse().ok()).unwrap_or(0);
    let inactive = read("memory.stat")
        .and_then(|t| {
            t.lines().find_map(|l| {
                let (k, v) = l.split_once(' ')?;
                (k == inactive_key).then(|| v.trim().parse::<u64>().ok()).flatten()
            })
        })
        .unwrap_or(0);
    Some(CgroupLimit { version, dir: dir.to_path_buf(), limit, used: usage.saturating_sub(inactive) })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(root: &Path, rel: &str, text: &str) {
        let p = root.join(rel);
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        std::fs::write(p, text).unwrap();
    }

    const MEMINFO: &str = "MemTotal:       32000000 kB\nMemFree:        20000000 kB\nMemAvailable:   24000000 kB\n";
    const UNLIMITED: &str = "Limit                     Soft Limit           Hard Limit           Units     \n\
        Max cpu time              unlimited            unlimited            seconds   \n\
        Max address space         unlimited            unlimited            bytes     \n";

    /// A cgroup v2 tree (a container: the process in /ci/job, the limit on
    /// /ci) is read from its files, with reclaimable page cache not counted.
    #[test]
    fn a_cgroup_v2_limit_is_read_from_the_tree_above_the_process() {
        let dir = tempfile::tempdir().unwrap();
        let r = dir.path();
        write(r, "proc/meminfo", MEMINFO);
        write(r, "proc/self/limits", UNLIMITED);
        write(r, "proc/self/status", "Name:\tvplab\nVmSize:\t  204800 kB\n");
        write(r, "proc/self/cgroup", "0::/ci/job\n");
        write(r, "proc/self/mountinfo", "24 1 0:21 / /sys/fs/cgroup rw,nosuid - cgroup2 cgroup2 rw,nsdelegate\n");
        write(r, "sys/fs/cgroup/memory.max", "max\n");
        write(r, "sys/fs/cgroup/ci/memory.max", "4000000000\n");
        write(r, "sys/fs/cgroup/ci/memory.current", "1500000000\n");
        write(r, "sys/fs/cgroup/ci/memory.stat", "anon 1000000000\nfile 500000000\ninactive_file 500000000\n");
        write(r, "sys/fs/cgroup/ci/job/memory.max", "max\n");
        write(r, "sys/fs/cgroup/ci/job/memory.current", "1000000\n");
        let limits = Limits::read_under(r);
        assert_eq!(limits.available, Some(24_000_000 * 1024));
        assert_eq!(limits.address_space, None);
        let c = limits.cgroup.clone().expect("the cgroup's limit");
        assert_eq!((c.version, c.limit, c.used), (2, 4_000_000_000, 1_000_000_000));
        assert_eq!(c.dir, Path::new("/sys/fs/cgroup/ci"));
        assert_eq!(limits.allowance(), Some(3_000_000_000));
        let line = limits.describe();
        assert!(
            line.starts_with(
                "memory: this process may use 3.00 GB (the 4.00 GB limit of its cgroup's memory.max, less 1.00 GB in use)"
            ),
            "{line}"
        );
        assert!(line.contains("cgroup limit 4.00 GB (cgroup v2 /sys/fs/cgroup/ci), 1.00 GB in use"), "{line}");
        let refused = check_against(&limits, "the scene", 5_000_000_000).unwrap_err().0;
        assert_eq!(refused, "the scene needs about 5.00 GB; this process may use 3.00 GB (the 4.00 GB limit of its cgroup's memory.max, less 1.00 GB in use)");
        assert!(check_against(&limits, "the scene", 2_900_000_000).is_ok());
    }

    /// cgroup v1 (this VM's kind: a hybrid mount, the memory controller on
    /// its own) and RLIMIT_AS: the least headroom binds.
    #[test]
    fn cgroup_v1_and_the_address_space_limit_bind_where_least() {
        let dir = tempfile::tempdir().unwrap();
        let r = dir.path();
        write(r, "proc/meminfo", MEMINFO);
        write(
            r,
            "proc/self/limits",
            &UNLIMITED.replace("Max address space         unlimited", "Max address space         8000000000"),
        );
        write(r, "proc/self/status", "VmPeak:\t 9999999 kB\nVmSize:\t 1000000 kB\n");
        write(r, "proc/self/cgroup", "5:devices:/\n4:memory:/runner/abc\n0::/\n");
        write(
            r,
            "proc/self/mountinfo",
            "30 25 0:26 / /sys/fs/cgroup/unified rw - cgroup2 cgroup2 rw\n\
             35 25 0:31 / /sys/fs/cgroup/memory rw,nosuid - cgroup cgroup rw,memory\n",
        );
        write(r, "sys/fs/cgroup/memory/memory.limit_in_bytes", "9223372036854771712\n");
        write(r, "sys/fs/cgroup/memory/runner/abc/memory.limit_in_bytes", "12000000000\n");
        write(r, "sys/fs/cgroup/memory/runner/abc/memory.usage_in_bytes", "2000000000\n");
        write(r, "sys/fs/cgroup/memory/runner/abc/memory.stat", "cache 0\ntotal_inactive_file 1000000000\n");
        let limits = Limits::read_under(r);
        let c = limits.cgroup.clone().unwrap();
        assert_eq!((c.version, c.limit, c.used), (1, 12_000_000_000, 1_000_000_000));
        let a = limits.address_space.unwrap();
        assert_eq!((a.limit, a.in_use), (8_000_000_000, 1_024_000_000));
        assert_eq!(limits.allowance(), Some(8_000_000_000 - 1_024_000_000));
        assert!(
            limits.may_use().contains("its 8.00 GB address-space limit (ulimit -v), less 1.02 GB mapped"),
            "{}",
            limits.may_use()
        );
        // Without the rlimit the cgroup binds; without either, MemAvailable.
        write(r, "proc/self/limits", UNLIMITED);
        assert_eq!(Limits::read_under(r).allowance(), Some(11_000_000_000));
        write(r, "proc/self/cgroup", "0::/\n");
        assert_eq!(Limits::read_under(r).allowance(), Some(24_000_000 * 1024));
        // Nothing readable: no limit is claimed, and nothing is refused.
        let empty = tempfile::tempdir().unwrap();
        let none = Limits::read_under(empty.path());
        assert_eq!(none, Limits::default());
        assert!(check_against(&none, "x", u64::MAX).is_ok());
    }

    /// The machine the tests run on has at least MemAvailable to report,
    /// and a fallible allocation of 128 TiB (more than x86-64 maps) reaches
    /// the allocator, fails, and is a sentence (the test binary has no backstop; try_vec must not abort).
    #[test]
    fn impossible_allocations_are_sentences() {
        assert!(Limits::read().available.is_some());
        let e = try_vec::<[f32; 4]>(1 << 43, "the test's buffer").unwrap_err().0;
        assert!(
            e.starts_with("allocating ") && e.contains("for the test's buffer failed: out of memory; this process may use"),
            "{e}"
        );
        assert_eq!(size(3_996_000_000), "4.00 GB");
        assert_eq!(size(12_345_000_000), "12.3 GB");
        assert_eq!(size(5_795_635), "6 MB");
    }
}
