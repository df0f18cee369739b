#!/bin/bash
# Flash and instructions of one signature verification per candidate crate under QEMU
# mps2-an386 (docs/lab-notes/2026-12-21-signing.md): bash bench/curves/run.sh [FEATURE…]
# Builds with Debian's Rust and -Zbuild-std=core, as `cargo xtask fw` does here; QEMU
# from the tool cache (`cargo xtask setup`). Flash: .vector_table + .text + .rodata +
# .data of the image (the `none` feature is the baseline without a verifier).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
qemu=${QEMU:-$HOME/.cache/myogrip/qemu-arm/usr/bin/qemu-system-arm}
features=${*:-none p256-cm4 salty ed25519-compact ed25519-dalek p256}
for f in $features; do
    (cd "$here" && RUSTC=/usr/bin/rustc RUSTC_BOOTSTRAP=1 /usr/bin/cargo build -q --release \
        -Zbuild-std=core --features "$f" --target-dir "$root/target/curves")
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
