#!/usr/bin/env bash
# Fuzzes arlight's parsers with cargo-fuzz (libFuzzer, nightly Rust): the .oni reader, the TUM
# folder reader, parameter files and bags (tests/fuzz). Seeds come from the project's own
# writers; each target runs FUZZ_SECONDS (default 600). A crash stops its target and leaves the
# input under tests/fuzz/artifacts/<target>/; keep it as a regression test of the parser. No
# sanitizer: the parsers are safe Rust, and what is looked for (panics, hangs, runaway
# allocations) needs none; AddressSanitizer would slow every run.
#   tools/fuzz.sh [TARGET …]        (default: oni tum config bag)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
seconds="${FUZZ_SECONDS:-600}"
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(oni tum config bag)
command -v cargo-fuzz >/dev/null || cargo +nightly install cargo-fuzz --locked
corpus="$root/target/fuzz-corpus"
cargo run --quiet --release --manifest-path "$root/tests/fuzz/Cargo.toml" --bin seeds -- "$corpus"
mkdir -p "$corpus/config"
cp "$root"/config/*.yaml "$corpus/config/"
logs="$root/target/fuzz-logs"
mkdir -p "$logs"
failed=()
for t in "${targets[@]}"; do
  echo "[fuzz] $t for ${seconds} s (log: $logs/$t.log)"
  if (cd "$root" && cargo +nightly fuzz run --sanitizer none --fuzz-dir tests/fuzz "$t" "$corpus/$t" -- \
        -max_total_time="$seconds" -max_len=65536 -rss_limit_mb=2048 -timeout=10) >"$logs/$t.log" 2>&1; then
    grep -E "^#[0-9]+" "$logs/$t.log" | tail -1 | sed "s/^/[fuzz] $t: /"
  else
    failed+=("$t")
    grep -E "SUMMARY|panicked|Test unit written" "$logs/$t.log" | sed "s/^/[fuzz] $t: /" || true
  fi
done
if [ ${#failed[@]} -gt 0 ]; then
  echo "[fuzz] findings in: ${failed[*]}" >&2
  exit 1
fi
echo "[fuzz] no findings in ${targets[*]} (${seconds} s each)"
