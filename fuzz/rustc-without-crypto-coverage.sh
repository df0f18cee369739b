#!/bin/sh
# rustc wrapper (fuzz/.cargo/config.toml): runs rustc as given, except that
# curve25519-dalek is compiled without the SanitizerCoverage pass. Instrumented, the field
# arithmetic of one signature check took about half of a `transfer` run; the arithmetic is
# still the real one, only libFuzzer gets no coverage from inside it.
rustc="$1"
shift
case " $* " in
*" --crate-name curve25519_dalek "*)
    for arg in "$@"; do
        shift
        [ "$arg" = "-Cpasses=sancov-module" ] || set -- "$@" "$arg"
    done
    ;;
esac
exec "$rustc" "$@"
