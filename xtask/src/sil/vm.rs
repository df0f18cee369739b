//! The vcan VM: Debian's x86-64 kernel with the CAN modules, a busybox initramfs holding one
//! test binary, booted under `qemu-system-x86_64` (TCG).
//!
//! Facts behind it (measured on the build machine): the machine's own kernel has no CAN, and
//! its `/dev/kvm` is a software hypervisor under which stock kernels crawl, so TCG is the
//! default (`MYOGRIP_VM_ACCEL=kvm` opts in). Installing Debian's `qemu-system-x86` would
//! remove the machine's `qemu-utils`, so it is unpacked (with `qemu-system-common`, `-data`
//! and `seabios`) into the tool cache like `qemu-system-arm`; so are `busybox-static` and
//! the kernel package, of which only the decompressed `vmlinux` (decompressing in the guest
//! costs 6–9 s a boot) and four modules are kept.
//!
//! Cache layout under [`setup::tools_dir`]`/vm`:
//! - `qemu/`: the unpacked QEMU tree (binary, firmware, its TCG module);
//! - `busybox/bin/busybox`;
//! - `KERNEL_PACKAGE/vmlinux` and `KERNEL_PACKAGE/modules/*.ko`, with `kernel` naming the
//!   package in use (resolved once, from `apt-cache depends linux-image-amd64`).
use std::collections::BTreeSet;
use std::io::{BufRead as _, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use anyhow::{Context, Result, bail};

use crate::setup::{self, Apt};
use crate::sh;

/// The CAN modules, in `insmod` order (vcan needs can-dev; the package has no modules.dep),
/// each with its folder inside `lib/modules/VERSION/kernel`.
const MODULES: &[(&str, &str)] = &[
    ("net/can", "can"),
    ("net/can", "can-raw"),
    ("drivers/net/can/dev", "can-dev"),
    ("drivers/net/can", "vcan"),
];
/// QEMU and its firmware: unpacked, never installed.
const QEMU_PACKAGES: &[&str] = &[
    "qemu-system-x86",
    "qemu-system-common",
    "qemu-system-data",
    "seabios",
];
/// Firmware files q35 with `-kernel` reads (SeaBIOS, the option ROMs that load the kernel).
const FIRMWARE_FILES: &[&str] = &[
    "seabios/bios-256k.bin",
    "qemu/linuxboot_dma.bin",
    "qemu/kvmvapic.bin",
];
/// Start of an xz stream: where the compressed kernel sits inside `vmlinuz`.
const XZ_MAGIC: &[u8] = &[0xFD, b'7', b'z', b'X', b'Z', 0x00];

/// The guest prints these on the serial console; the host reads the boot time and the
/// test's exit status from them.
pub const MARK_INIT: &str = "MYOGRIP-VM: init";
pub const MARK_READY: &str = "MYOGRIP-VM: vcan0 up";
pub const MARK_EXIT: &str = "MYOGRIP-VM: exit ";
/// Exit status the init reports when the VM could not be set up (modules, vcan0).
pub const SETUP_FAILED: i32 = 125;

fn vm_dir() -> PathBuf {
    setup::tools_dir().join("vm")
}

/// Everything a boot needs, found in the cache.
#[derive(Debug, Clone)]
pub struct Assets {
    qemu_root: PathBuf,
    busybox: PathBuf,
    vmlinux: PathBuf,
    /// In `insmod` order.
    modules: Vec<PathBuf>,
}

impl Assets {
    fn qemu(&self) -> PathBuf {
        self.qemu_root.join("usr/bin/qemu-system-x86_64")
    }

    fn share(&self) -> PathBuf {
        self.qemu_root.join("usr/share")
    }

    /// The cached assets, or None if any piece is missing or QEMU does not start.
    pub fn find() -> Option<Assets> {
        let kernel = std::fs::read_to_string(vm_dir().join("kernel")).ok()?;
        let kernel_dir = vm_dir().join(kernel.trim());
        let assets = Assets {
            qemu_root: vm_dir().join("qemu"),
            busybox: vm_dir().join("busybox/bin/busybox"),
            vmlinux: kernel_dir.join("vmlinux"),
            modules: MODULES
                .iter()
                .map(|(_, m)| kernel_dir.join("modules").join(format!("{m}.ko")))
                .collect(),
        };
        let files_present = assets.busybox.is_file()
            && assets.vmlinux.is_file()
            && assets.modules.iter().all(|m| m.is_file())
            && FIRMWARE_FILES
                .iter()
                .all(|f| assets.share().join(f).is_file());
        (files_present && qemu_runs(&assets)).then_some(assets)
    }
}

fn qemu_command(assets: &Assets) -> Command {
    let mut cmd = Command::new(assets.qemu());
    // Its accelerator ops are a loadable module; the system has none (or another version's).
    cmd.env(
        "QEMU_MODULE_DIR",
        assets.qemu_root.join("usr/lib/x86_64-linux-gnu/qemu"),
    );
    cmd
}

fn qemu_runs(assets: &Assets) -> bool {
    sh::output(qemu_command(assets).arg("--version")).is_some()
}

/// `cargo xtask setup`'s part: unpacks whatever of the VM is missing; idempotent.
pub fn ensure(apt: &mut Apt) -> Result<Assets> {
    if let Some(assets) = Assets::find() {
        println!("setup: the vcan VM is ready in {}", vm_dir().display());
        return Ok(assets);
    }
    let started = Instant::now();
    let download = setup::tools_dir().join("debs/vm");
    // A clean download folder: `newest_deb` then sees only this run's versions.
    if download.exists() {
        std::fs::remove_dir_all(&download)?;
    }
    std::fs::create_dir_all(&download)
        .with_context(|| format!("creating {}", download.display()))?;
    std::fs::create_dir_all(vm_dir())?;
    ensure_xz(apt)?;
    ensure_qemu(apt, &download)?;
    ensure_busybox(apt, &download)?;
    ensure_kernel(apt, &download)?;
    let downloaded = debs_size(&download);
    std::fs::remove_dir_all(&download).ok();
    let assets = Assets::find().with_context(|| {
        format!(
            "the vcan VM in {} is incomplete after setup (or its QEMU does not start)",
            vm_dir().display()
        )
    })?;
    println!(
        "setup: vcan VM ready in {:.1} s ({:.1} MB downloaded)",
        started.elapsed().as_secs_f64(),
        downloaded as f64 / 1e6
    );
    Ok(assets)
}

fn ensure_xz(apt: &mut Apt) -> Result<()> {
    if sh::output(Command::new("xz").arg("--version")).is_none() {
        println!("setup: installing xz-utils (to unpack the kernel)");
        apt.install(&["xz-utils"])?;
    }
    Ok(())
}

fn download(apt: &mut Apt, dir: &Path, packages: &[&str]) -> Result<()> {
    apt.update_once()?;
    sh::run(
        Command::new("apt-get")
            .arg("download")
            .args(packages)
            .current_dir(dir),
    )
}

fn ensure_qemu(apt: &mut Apt, dir: &Path) -> Result<()> {
    let dest = vm_dir().join("qemu");
    let probe = Assets {
        qemu_root: dest.clone(),
        busybox: PathBuf::new(),
        vmlinux: PathBuf::new(),
        modules: Vec::new(),
    };
    if qemu_runs(&probe)
        && FIRMWARE_FILES
            .iter()
            .all(|f| probe.share().join(f).is_file())
    {
        return Ok(());
    }
    println!(
        "setup: unpacking qemu-system-x86 into {} (not installing it)",
        dest.display()
    );
    download(apt, dir, QEMU_PACKAGES)?;
    for package in QEMU_PACKAGES {
        let deb = setup::newest_deb(dir, &format!("{package}_"))?;
        sh::run(Command::new("dpkg").arg("-x").arg(&deb).arg(&dest))?;
    }
    let libs = setup::missing_library_dependencies("qemu-system-x86")?;
    if !libs.is_empty() {
        let libs: Vec<&str> = libs.iter().map(String::as_str).collect();
        println!(
            "setup: installing qemu-system-x86's libraries: {}",
            libs.join(" ")
        );
        apt.install(&libs)?;
    }
    if !qemu_runs(&probe) {
        bail!("{} does not run after unpacking", probe.qemu().display());
    }
    Ok(())
}

fn ensure_busybox(apt: &mut Apt, dir: &Path) -> Result<()> {
    let dest = vm_dir().join("busybox");
    if dest.join("bin/busybox").is_file() {
        return Ok(());
    }
    println!("setup: unpacking busybox-static into {}", dest.display());
    download(apt, dir, &["busybox-static"])?;
    let deb = setup::newest_deb(dir, "busybox-static_")?;
    sh::run(Command::new("dpkg").arg("-x").arg(&deb).arg(&dest))
}

/// The real kernel package behind `linux-image-amd64` (e.g. `linux-image-6.1.0-58-amd64`).
fn kernel_package(apt: &mut Apt) -> Result<String> {
    apt.update_once()?;
    let depends = sh::output(Command::new("apt-cache").args(["depends", "linux-image-amd64"]))
        .context("apt-cache depends linux-image-amd64")?;
    depends
        .lines()
        .filter_map(|l| l.trim().strip_prefix("Depends: "))
        .find(|p| p.starts_with("linux-image-") && !p.contains('<'))
        .map(str::to_owned)
        .context("linux-image-amd64 depends on no linux-image-* package")
}

fn ensure_kernel(apt: &mut Apt, dir: &Path) -> Result<()> {
    let current = std::fs::read_to_string(vm_dir().join("kernel")).ok();
    if let Some(current) = current {
        let kdir = vm_dir().join(current.trim());
        let complete = kdir.join("vmlinux").is_file()
            && MODULES
                .iter()
                .all(|(_, m)| kdir.join(format!("modules/{m}.ko")).is_file());
        if complete {
            return Ok(());
        }
    }
    let package = kernel_package(apt)?;
    let kdir = vm_dir().join(&package);
    println!(
        "setup: extracting vmlinux and the CAN modules of {package} into {}",
        kdir.display()
    );
    download(apt, dir, &[&package])?;
    let deb = setup::newest_deb(dir, &format!("{package}_"))?;
    let unpacked = dir.join("kernel");
    std::fs::create_dir_all(&unpacked)?;
    // Only the kernel image and the four modules (the package unpacks to ~400 MB).
    let mut patterns = vec!["./boot/vmlinuz-*".to_owned()];
    for (folder, module) in MODULES {
        patterns.push(format!("./lib/modules/*/kernel/{folder}/{module}.ko*"));
    }
    let tar = format!(
        "dpkg-deb --fsys-tarfile '{}' | tar -x -C '{}' --wildcards {}",
        deb.display(),
        unpacked.display(),
        patterns
            .iter()
            .map(|p| format!("'{p}'"))
            .collect::<Vec<_>>()
            .join(" ")
    );
    sh::run(Command::new("sh").args(["-c", &tar]))?;
    let modules_out = kdir.join("modules");
    std::fs::create_dir_all(&modules_out)?;
    let vmlinuz = single_match(&unpacked.join("boot"), "vmlinuz-")?;
    extract_vmlinux(&vmlinuz, &kdir.join("vmlinux"))?;
    let lib_modules = unpacked.join("lib/modules");
    let version = std::fs::read_dir(&lib_modules)?
        .filter_map(|e| e.ok())
        .map(|e| e.path())
        .next()
        .with_context(|| format!("no kernel version folder in {}", lib_modules.display()))?;
    for (folder, module) in MODULES {
        let folder = version.join("kernel").join(folder);
        let plain = folder.join(format!("{module}.ko"));
        let xz = folder.join(format!("{module}.ko.xz"));
        let out = modules_out.join(format!("{module}.ko"));
        if plain.is_file() {
            std::fs::copy(&plain, &out)?;
        } else if xz.is_file() {
            let bytes = xz_decompress(&std::fs::read(&xz)?)?;
            std::fs::write(&out, bytes)?;
        } else {
            bail!("{package} has no {module}.ko(.xz) in {}", folder.display());
        }
    }
    std::fs::write(vm_dir().join("kernel"), &package)?;
    Ok(())
}

fn single_match(dir: &Path, prefix: &str) -> Result<PathBuf> {
    std::fs::read_dir(dir)
        .with_context(|| format!("reading {}", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .find(|p| {
            p.file_name()
                .and_then(|n| n.to_str())
                .is_some_and(|n| n.starts_with(prefix))
        })
        .with_context(|| format!("no {prefix}* in {}", dir.display()))
}

/// Decompresses an xz stream (trailing bytes after the first stream are ignored).
fn xz_decompress(bytes: &[u8]) -> Result<Vec<u8>> {
    use std::io::Write as _;
    let mut child = Command::new("xz")
        .args(["-dc", "--single-stream"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .context("starting xz")?;
    let mut stdin = child.stdin.take().context("xz stdin")?;
    let input = bytes.to_vec();
    let writer = std::thread::spawn(move || stdin.write_all(&input));
    let out = child.wait_with_output()?;
    // xz may stop reading early (the rest is not its stream): a broken pipe is fine.
    let _ = writer.join();
    if !out.status.success() {
        bail!("xz failed: {}", String::from_utf8_lossy(&out.stderr).trim());
    }
    Ok(out.stdout)
}

/// The kernel ELF inside a bzImage: the first xz stream that decompresses to an ELF file.
fn extract_vmlinux(vmlinuz: &Path, out: &Path) -> Result<()> {
    let image = std::fs::read(vmlinuz)?;
    let starts = image
        .windows(XZ_MAGIC.len())
        .enumerate()
        .filter(|(_, w)| *w == XZ_MAGIC)
        .map(|(i, _)| i);
    for start in starts {
        let Some(stream) = image.get(start..) else {
            continue;
        };
        if let Ok(elf) = xz_decompress(stream)
            && elf.starts_with(b"\x7fELF")
        {
            std::fs::write(out, elf)?;
            return Ok(());
        }
    }
    bail!("no xz-compressed ELF kernel inside {}", vmlinuz.display())
}

/// Bytes of the `.deb` files in `dir`: what was downloaded.
fn debs_size(dir: &Path) -> u64 {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return 0;
    };
    entries
        .filter_map(|e| e.ok())
        .filter(|e| e.path().extension().is_some_and(|x| x == "deb"))
        .map(|e| e.metadata().map_or(0, |m| m.len()))
        .sum()
}

/// What goes into one boot: a program, what it needs, and how to start it.
#[derive(Debug, Default)]
pub struct Guest {
    /// Host executables, put in [`GUEST_BIN`] under their file name (the first one runs).
    pub binaries: Vec<PathBuf>,
    /// (host path, path below [`GUEST_ROOT`]) of data files.
    pub files: Vec<(PathBuf, PathBuf)>,
    pub args: Vec<String>,
    pub env: Vec<(String, String)>,
}

/// Where the guest finds the executables (also first in its `PATH`); env `MYOGRIP_SIL_BIN`.
pub const GUEST_BIN: &str = "/sil/bin";
/// The guest's working folder, holding the data files at their workspace-relative paths;
/// env `MYOGRIP_SIL_ROOT`.
pub const GUEST_ROOT: &str = "/sil/root";
const GUEST_MODULES: &str = "/lib/modules/myogrip";

/// Writes the initramfs for `guest` to `out` (a newc cpio archive, uncompressed).
pub fn write_initramfs(assets: &Assets, guest: &Guest, out: &Path) -> Result<()> {
    let main = guest.binaries.first().context("a guest needs a binary")?;
    let mut cpio = Cpio::default();
    for dir in [
        "proc", "sys", "dev", "tmp", "run", "sbin", "usr/bin", "usr/sbin",
    ] {
        cpio.dir_all(dir);
    }
    // The kernel opens it for init's stdio before anything is mounted.
    cpio.char_device("dev/console", 0o600, 5, 1);
    cpio.file("bin/busybox", 0o755, &read(&assets.busybox)?);
    let mut insmods = String::new();
    for module in &assets.modules {
        let name = file_name(module)?;
        let guest_path = format!("{GUEST_MODULES}/{name}");
        cpio.file(&guest_path, 0o644, &read(module)?);
        insmods.push_str(&format!("insmod {guest_path} || fail 'insmod {name}'\n"));
    }
    let mut libraries = BTreeSet::new();
    let mut names = BTreeSet::new();
    for binary in &guest.binaries {
        if !names.insert(file_name(binary)?) {
            bail!("two guest executables are named {}", file_name(binary)?);
        }
        cpio.file(
            &format!("{GUEST_BIN}/{}", file_name(binary)?),
            0o755,
            &without_debug_info(binary, out)?,
        );
        libraries.extend(shared_libraries(binary)?);
    }
    // At the paths the dynamic loader looks in, with the symlinks resolved.
    for lib in &libraries {
        cpio.file(&lib.to_string_lossy(), 0o755, &read(lib)?);
    }
    cpio.dir_all(GUEST_ROOT);
    for (host, rel) in &guest.files {
        if rel.is_absolute() || rel.components().any(|c| c.as_os_str() == "..") {
            bail!("guest file path {} must stay below the root", rel.display());
        }
        cpio.file(
            &format!("{GUEST_ROOT}/{}", rel.display()),
            0o644,
            &read(host)?,
        );
    }
    let script = init_script(&file_name(main)?, &insmods, guest);
    cpio.file("init", 0o755, script.as_bytes());
    std::fs::write(out, cpio.finish()).with_context(|| format!("writing {}", out.display()))
}

/// `binary` without its DWARF (a debug build is mostly that: 15 MB → 1 MB for the smoke
/// test, and every MB costs boot time under TCG). Symbols stay, and so do panic locations
/// (they are compiled in). Unchanged if `objcopy` is missing or fails.
fn without_debug_info(binary: &Path, out: &Path) -> Result<Vec<u8>> {
    let stripped = out.with_extension(format!("{}.stripped", file_name(binary)?));
    let ok = Command::new("objcopy")
        .arg("--strip-debug")
        .arg(binary)
        .arg(&stripped)
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    let bytes = if ok { read(&stripped)? } else { read(binary)? };
    std::fs::remove_file(&stripped).ok();
    Ok(bytes)
}

fn read(path: &Path) -> Result<Vec<u8>> {
    std::fs::read(path).with_context(|| format!("reading {}", path.display()))
}

fn file_name(path: &Path) -> Result<String> {
    path.file_name()
        .and_then(|n| n.to_str())
        .map(str::to_owned)
        .with_context(|| format!("{} has no file name", path.display()))
}

/// The libraries and the dynamic loader `ldd` names for `binary` (none for a static one).
fn shared_libraries(binary: &Path) -> Result<Vec<PathBuf>> {
    let out = Command::new("ldd")
        .arg(binary)
        .output()
        .context("starting ldd")?;
    let text = String::from_utf8_lossy(&out.stdout);
    if !out.status.success() {
        // "not a dynamic executable": nothing to copy.
        return Ok(Vec::new());
    }
    parse_ldd(&text).with_context(|| format!("ldd {}", binary.display()))
}

fn parse_ldd(text: &str) -> Result<Vec<PathBuf>> {
    let mut libs = Vec::new();
    for line in text.lines().map(str::trim) {
        if line.contains("=> not found") {
            bail!("a library is missing: {line}");
        }
        // `name => /path (0x…)`, `/lib64/ld-linux-x86-64.so.2 (0x…)`, or the vDSO.
        let path = line.split_once("=> ").map_or(line, |(_, p)| p);
        let path = path.split(" (").next().unwrap_or("").trim();
        if path.starts_with('/') {
            libs.push(PathBuf::from(path));
        }
    }
    Ok(libs)
}

/// `'…'` for sh, with embedded quotes closed and escaped.
fn shell_quote(s: &str) -> String {
    format!("'{}'", s.replace('\'', r"'\''"))
}

fn init_script(main: &str, insmods: &str, guest: &Guest) -> String {
    let args: Vec<String> = guest.args.iter().map(|a| shell_quote(a)).collect();
    let mut env = String::new();
    for (key, value) in &guest.env {
        env.push_str(&format!("export {key}={}\n", shell_quote(value)));
    }
    format!(
        r#"#!/bin/busybox sh
/bin/busybox --install -s /bin
mount -t proc proc /proc
mount -t sysfs sys /sys
mount -t devtmpfs dev /dev
echo "{MARK_INIT}"
fail() {{
    echo "vm init: $1 failed"
    echo "{MARK_EXIT}{SETUP_FAILED}"
    poweroff -f
}}
{insmods}ip link add dev vcan0 type vcan || fail 'ip link add vcan0'
ip link set vcan0 up || fail 'ip link set vcan0 up'
echo "{MARK_READY}"
export PATH={GUEST_BIN}:/bin:/sbin:/usr/bin:/usr/sbin
export HOME=/tmp
export RUST_BACKTRACE=1
export MYOGRIP_SIL_BIN={GUEST_BIN}
export MYOGRIP_SIL_ROOT={GUEST_ROOT}
{env}cd {GUEST_ROOT}
{GUEST_BIN}/{main} {args} </dev/console
echo "{MARK_EXIT}$?"
poweroff -f
"#,
        args = args.join(" ")
    )
}

/// A newc ("070701") cpio archive, as the kernel's initramfs unpacker reads it.
#[derive(Default)]
struct Cpio {
    out: Vec<u8>,
    names: BTreeSet<String>,
    next_inode: u32,
}

impl Cpio {
    const DIR: u32 = 0o040_000;
    const FILE: u32 = 0o100_000;
    const CHAR: u32 = 0o020_000;

    fn entry(&mut self, name: &str, mode: u32, rdev: (u32, u32), data: &[u8]) {
        self.next_inode = self.next_inode.wrapping_add(1);
        let nlink = if mode & Self::DIR != 0 { 2 } else { 1 };
        let size = u32::try_from(data.len()).expect("initramfs members are below 4 GiB");
        let name_size = u32::try_from(name.len() + 1).expect("short names");
        let fields = [
            self.next_inode,
            mode,
            0, // uid
            0, // gid
            nlink,
            0, // mtime: fixed, so the same inputs give the same archive
            size,
            0, // dev major
            0, // dev minor
            rdev.0,
            rdev.1,
            name_size,
            0, // check
        ];
        self.out.extend_from_slice(b"070701");
        for field in fields {
            self.out
                .extend_from_slice(format!("{field:08X}").as_bytes());
        }
        self.out.extend_from_slice(name.as_bytes());
        self.out.push(0);
        self.pad();
        self.out.extend_from_slice(data);
        self.pad();
    }

    fn pad(&mut self) {
        while !self.out.len().is_multiple_of(4) {
            self.out.push(0);
        }
    }

    /// `path` and its parents, each once (the unpacker does not create parents).
    fn dir_all(&mut self, path: &str) {
        let mut so_far = String::new();
        for part in path.trim_matches('/').split('/').filter(|p| !p.is_empty()) {
            if !so_far.is_empty() {
                so_far.push('/');
            }
            so_far.push_str(part);
            if self.names.insert(so_far.clone()) {
                self.entry(&so_far.clone(), Self::DIR | 0o755, (0, 0), &[]);
            }
        }
    }

    fn parent_of(&mut self, path: &str) -> String {
        let path = path.trim_start_matches('/').to_owned();
        if let Some((parent, _)) = path.rsplit_once('/') {
            self.dir_all(parent);
        }
        path
    }

    /// A regular file; a path already in the archive is kept as it was.
    fn file(&mut self, path: &str, perms: u32, data: &[u8]) {
        let path = self.parent_of(path);
        if self.names.insert(path.clone()) {
            self.entry(&path, Self::FILE | perms, (0, 0), data);
        }
    }

    fn char_device(&mut self, path: &str, perms: u32, major: u32, minor: u32) {
        let path = self.parent_of(path);
        if self.names.insert(path.clone()) {
            self.entry(&path, Self::CHAR | perms, (major, minor), &[]);
        }
    }

    fn finish(mut self) -> Vec<u8> {
        self.entry("TRAILER!!!", 0, (0, 0), &[]);
        // The kernel reads the archive in 512-byte blocks, like cpio writes it.
        while !self.out.len().is_multiple_of(512) {
            self.out.push(0);
        }
        self.out
    }
}

/// What one boot did.
#[derive(Debug)]
pub struct Boot {
    /// The guest console, lines without CR.
    pub console: String,
    /// The test's exit status from the guest's exit marker; None if the guest never
    /// printed one (a panic, a hang, a crash of the VM).
    pub status: Option<i32>,
    pub timed_out: bool,
    /// From starting QEMU to the init's first line, and to vcan0 being up.
    pub to_init: Option<Duration>,
    pub to_ready: Option<Duration>,
    pub elapsed: Duration,
}

/// The accelerator: TCG unless `MYOGRIP_VM_ACCEL=kvm` (this machine's KVM crawls).
fn accel_args() -> [&'static str; 4] {
    match std::env::var("MYOGRIP_VM_ACCEL").as_deref() {
        Ok("kvm") => ["-accel", "kvm", "-cpu", "host"],
        _ => ["-accel", "tcg", "-cpu", "max"],
    }
}

/// Time QEMU gets to power off after the exit marker before it is killed.
const POWEROFF_GRACE: Duration = Duration::from_secs(10);

/// Boots `initramfs`, streaming the console to stdout (each line after `prefix`), and
/// kills QEMU after `timeout`.
pub fn boot(assets: &Assets, initramfs: &Path, timeout: Duration, prefix: &str) -> Result<Boot> {
    let mut cmd = qemu_command(assets);
    cmd.args(accel_args())
        .args(["-machine", "q35", "-m", "1G", "-smp", "1"])
        .args(["-nodefaults", "-no-reboot", "-display", "none"])
        .args(["-serial", "stdio"])
        .args(["-device", "isa-debug-exit,iobase=0xf4,iosize=0x04"])
        .arg("-L")
        .arg(assets.share().join("qemu"))
        .arg("-L")
        .arg(assets.share().join("seabios"))
        .arg("-kernel")
        .arg(&assets.vmlinux)
        .arg("-initrd")
        .arg(initramfs)
        .args(["-append", "console=ttyS0 rdinit=/init panic=-1 quiet"])
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    let started = Instant::now();
    let mut child = cmd
        .spawn()
        .with_context(|| format!("starting {}", assets.qemu().display()))?;
    let (tx, rx) = mpsc::channel::<String>();
    let mut readers = Vec::new();
    for stream in [
        child
            .stdout
            .take()
            .map(|s| Box::new(s) as Box<dyn std::io::Read + Send>),
        child
            .stderr
            .take()
            .map(|s| Box::new(s) as Box<dyn std::io::Read + Send>),
    ]
    .into_iter()
    .flatten()
    {
        let tx = tx.clone();
        readers.push(std::thread::spawn(move || {
            let mut reader = BufReader::new(stream);
            let mut buf = Vec::new();
            while reader.read_until(b'\n', &mut buf).is_ok_and(|n| n > 0) {
                let line = String::from_utf8_lossy(&buf);
                let line = line.trim_end_matches(['\n', '\r']).to_owned();
                if tx.send(line).is_err() {
                    break;
                }
                buf.clear();
            }
        }));
    }
    drop(tx);
    let mut boot = Boot {
        console: String::new(),
        status: None,
        timed_out: false,
        to_init: None,
        to_ready: None,
        elapsed: Duration::ZERO,
    };
    let mut exit_seen: Option<Instant> = None;
    let mut exited = false;
    loop {
        match rx.recv_timeout(Duration::from_millis(20)) {
            Ok(line) => {
                if line.contains(MARK_INIT) && boot.to_init.is_none() {
                    boot.to_init = Some(started.elapsed());
                }
                if line.contains(MARK_READY) && boot.to_ready.is_none() {
                    boot.to_ready = Some(started.elapsed());
                }
                if let Some(status) = parse_exit_marker(&line) {
                    boot.status = Some(status);
                    exit_seen.get_or_insert_with(Instant::now);
                }
                println!("{prefix}{line}");
                boot.console.push_str(&line);
                boot.console.push('\n');
                continue;
            }
            Err(mpsc::RecvTimeoutError::Disconnected) if exited => break,
            Err(_) => {}
        }
        if !exited && child.try_wait()?.is_some() {
            exited = true;
        }
        let overdue = started.elapsed() > timeout;
        let lingering = exit_seen.is_some_and(|t| t.elapsed() > POWEROFF_GRACE);
        if !exited && (overdue || lingering) {
            boot.timed_out = overdue && exit_seen.is_none();
            child.kill().ok();
            child.wait().ok();
            exited = true;
        }
    }
    for reader in readers {
        reader.join().ok();
    }
    boot.elapsed = started.elapsed();
    Ok(boot)
}

/// The status in a `MYOGRIP-VM: exit N` line (anywhere in it: kernel messages may share
/// the line).
pub fn parse_exit_marker(line: &str) -> Option<i32> {
    let (_, rest) = line.split_once(MARK_EXIT)?;
    let digits: String = rest.chars().take_while(char::is_ascii_digit).collect();
    digits.parse().ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Reads back the entries of a newc archive.
    /// (name, mode, rdev, data).
    type Entry = (String, u32, (u32, u32), Vec<u8>);

    fn read_cpio(mut bytes: &[u8]) -> Vec<Entry> {
        let mut entries = Vec::new();
        let mut offset = 0usize;
        let align = |n: usize| n.div_ceil(4) * 4;
        loop {
            assert_eq!(&bytes[..6], b"070701", "magic at offset {offset}");
            let field = |i: usize| {
                let s = std::str::from_utf8(&bytes[6 + 8 * i..14 + 8 * i]).unwrap();
                u32::from_str_radix(s, 16).unwrap()
            };
            let (mode, size, rdev) = (field(1), field(6) as usize, (field(9), field(10)));
            let name_size = field(11) as usize;
            let name = std::str::from_utf8(&bytes[110..110 + name_size - 1]).unwrap();
            assert_eq!(bytes[110 + name_size - 1], 0, "name is NUL-terminated");
            let data_start = align(110 + name_size);
            let data = bytes[data_start..data_start + size].to_vec();
            if name == "TRAILER!!!" {
                break;
            }
            entries.push((name.to_owned(), mode, rdev, data));
            let next = align(data_start + size);
            offset += next;
            bytes = &bytes[next..];
        }
        entries
    }

    #[test]
    fn the_archive_lists_parents_before_children_and_pads_to_four_bytes() {
        let mut cpio = Cpio::default();
        cpio.file("/a/b/c.txt", 0o644, b"hello");
        cpio.file("a/b/c.txt", 0o644, b"second copy is ignored");
        cpio.char_device("dev/console", 0o600, 5, 1);
        let bytes = cpio.finish();
        assert_eq!(bytes.len() % 512, 0);
        let entries = read_cpio(&bytes);
        let names: Vec<&str> = entries.iter().map(|e| e.0.as_str()).collect();
        assert_eq!(names, ["a", "a/b", "a/b/c.txt", "dev", "dev/console"]);
        assert_eq!(entries[0].1, 0o040_755);
        assert_eq!(
            (entries[2].1, entries[2].3.as_slice()),
            (0o100_644, &b"hello"[..])
        );
        assert_eq!((entries[4].1, entries[4].2), (0o020_600, (5, 1)));
    }

    #[test]
    fn ldd_output_names_libraries_and_the_loader_but_not_the_vdso() {
        let text = "\tlinux-vdso.so.1 (0x00007ffd)\n\
                    \tlibgcc_s.so.1 => /lib/x86_64-linux-gnu/libgcc_s.so.1 (0x00007f1)\n\
                    \tlibc.so.6 => /lib/x86_64-linux-gnu/libc.so.6 (0x00007f2)\n\
                    \t/lib64/ld-linux-x86-64.so.2 (0x00007f3)\n";
        let libs = parse_ldd(text).unwrap();
        assert_eq!(
            libs,
            [
                "/lib/x86_64-linux-gnu/libgcc_s.so.1",
                "/lib/x86_64-linux-gnu/libc.so.6",
                "/lib64/ld-linux-x86-64.so.2"
            ]
            .map(PathBuf::from)
        );
        assert!(parse_ldd("\tlibfoo.so => not found\n").is_err());
    }

    #[test]
    fn the_exit_marker_is_found_inside_a_line() {
        assert_eq!(parse_exit_marker("MYOGRIP-VM: exit 0"), Some(0));
        assert_eq!(
            parse_exit_marker("[ 1.2] x MYOGRIP-VM: exit 101\r"),
            Some(101)
        );
        assert_eq!(parse_exit_marker("MYOGRIP-VM: exit "), None);
        assert_eq!(parse_exit_marker("echo \"MYOGRIP-VM: exit $?\""), None);
    }

    #[test]
    fn shell_quoting_survives_quotes() {
        assert_eq!(shell_quote("a b"), "'a b'");
        assert_eq!(shell_quote("it's"), r"'it'\''s'");
    }
}
