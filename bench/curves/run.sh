#!/bin/bash
# Flash and instructions of one signature verification per candidate crate under QEMU
# mps2-an386 (docs/lab-notes/2026-12-21-signing.md): bash bench/curves/run.sh [FEATURE…]
# Builds with Debian's Rust and -Zbuild-std=core, as `cargo xtask fw` does here; QEMU
# from the tool cache (`cargo xtask setup`). Flash: .vector_table + .text + .rodata +
# .data of the image (the `none` feature is the baseline without a verifier). p256-cm4 is
# built with one instruction patched (p256-cm4-0.4.0-ldr.patch), the others as published.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
qemu=${QEMU:-$HOME/.cache/myogrip/qemu-arm/usr/bin/qemu-system-arm}
features=${*:-none p256-cm4 salty ed25519-compact ed25519-dalek p256}
for f in $features; do
    extra=()
    if [ "$f" = p256-cm4 ]; then
        # p256-cm4 0.4.0's mul288x288 has a one-register LDM.W that QEMU (7.2) UNDEFs and a
        # Cortex-M4 executes as a load: build it from a copy of its registry source with that
        # one instruction as the equivalent LDR (p256-cm4-0.4.0-ldr.patch says why). The
        # patch and a copy of the lock file (the patched crate is a path source there) live
        # under the target directory, so the committed Cargo.lock stays the registry's.
        manifest=$(cd "$here" && RUSTC=/usr/bin/rustc /usr/bin/cargo metadata -q --locked \
            --format-version 1 --features p256-cm4 --filter-platform thumbv7em-none-eabihf |
            python3 -c 'import json, sys
print(next(p["manifest_path"] for p in json.load(sys.stdin)["packages"]
           if p["name"] == "p256-cm4" and p["version"] == "0.4.0"))')
        patched=$root/target/curves/p256-cm4-0.4.0-ldr
        rm -rf "$patched" && mkdir -p "$root/target/curves/p256-cm4-lock"
        cp -r "$(dirname "$manifest")" "$patched"
        patch -s -p1 -d "$patched" <"$here/p256-cm4-0.4.0-ldr.patch"
        cp "$here/Cargo.lock" "$root/target/curves/p256-cm4-lock/Cargo.lock"
        extra=(--config "patch.crates-io.p256-cm4.path='$patched'" -Zlockfile-path
            --config "resolver.lockfile-path='$root/target/curves/p256-cm4-lock/Cargo.lock'")
    fi
    (cd "$here" && RUSTC=/usr/bin/rustc RUSTC_BOOTSTRAP=1 /usr/bin/cargo build -q --release \
        -Zbuild-std=core --features "$f" --target-dir "$root/target/curves" "${extra[@]}")
    elf=$root/target/curves/thumbv7em-none-eabihf/release/myogrip-curves
    flash=$(readelf -SW "$elf" | python3 -c '
import sys
names = {".vector_table", ".text", ".rodata", ".data"}
print(sum(int(l.split("]", 1)[1].split()[4], 16) for l in sys.stdin
          if "]" in l and l.split("]", 1)[1].split()[:1] and l.split("]", 1)[1].split()[0] in names))')
    echo "== $f: flash ${flash:-?} B"
    timeout 300 "$qemu" -cpu cortex-m4 -M mps2-an386 -nographic \
        -semihosting-config enable=on,target=native -icount shift=0 -kernel "$elf" </dev/null \
        || echo "   exit $? (1: a wrong verdict, 2: panic, 3: HardFault)"
done
