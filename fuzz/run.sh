#!/usr/bin/env bash
# Builds the fuzz targets and runs each for SECONDS (default 60), one after
# the other (one fuzzer process at a time, one thread each). Exits non-zero
# if a build fails or any target finds a crash (the input is then under
# fuzz/artifacts/<target>/). See README.md.
#
#   fuzz/run.sh [SECONDS]
#
# Environment:
#   FUZZ_TARGETS="a b"  only these targets (default: every target)
#   FUZZ_TIMEOUT=N      an input running N s is a hang, reported as a crash
#                       (default 60: this machine was seen to stall a process
#                       for 20-25 s, host steal time, which 10 s mistook for
#                       hangs)
#   FUZZ_IN_PLACE=1     add new inputs to the committed corpus/<target>/
#                       (default: to target/corpus/<target>/, which is not
#                       committed; the committed corpus is read either way)
set -uo pipefail

seconds="${1:-60}"
case "$seconds" in
'' | *[!0-9]*)
	echo "usage: $0 [SECONDS]" >&2
	exit 2
	;;
esac

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
cd "$here" || exit 2

# cargo-fuzz passes nightly flags (-Zsanitizer=..., -Cpasses=sancov-module);
# on a stable toolchain RUSTC_BOOTSTRAP=1 lets them through, and `-s none`
# asks for no sanitizer (the targets are safe Rust: panics are the bugs).
export RUSTC_BOOTSTRAP=1
# The crate predicts and fits through rayon: one thread (the targets also
# pin the pool; this covers anything that starts before them).
export RAYON_NUM_THREADS=1

if ! cargo fuzz --version >/dev/null 2>&1; then
	echo "run.sh: installing cargo-fuzz" >&2
	cargo install cargo-fuzz --locked || exit 2
fi

targets="${FUZZ_TARGETS:-$(cargo fuzz list)}"
logs="$here/target/fuzz-logs"
mkdir -p "$logs"

echo "run.sh: building $(echo $targets)" >&2
if ! cargo fuzz build -s none; then
	echo "run.sh: build failed" >&2
	exit 2
fi

# model_file: JSON and field-name tokens, and room to grow past the
# 3.6 KB seed; stream_push: up to 512 samples (10 spots of the model)
declare -A extra=(
	[model_file]="-dict=$here/model_file.dict -max_len=8192"
	[stream_push]="-max_len=8192"
)
failed=()
summary=()
for target in $targets; do
	if [ "${FUZZ_IN_PLACE:-0}" = 1 ]; then
		corpora=("corpus/$target")
	else
		mkdir -p "target/corpus/$target"
		corpora=("target/corpus/$target" "corpus/$target")
	fi
	mkdir -p "corpus/$target"
	log="$logs/$target.log"
	echo "run.sh: $target for ${seconds}s (log: $log)" >&2
	cargo fuzz run -s none "$target" "${corpora[@]}" -- \
		-max_total_time="$seconds" -timeout="${FUZZ_TIMEOUT:-60}" -rss_limit_mb=2048 \
		-print_final_stats=1 ${extra[$target]:-} >"$log" 2>&1
	status=$?
	execs="$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)"
	if [ -z "$execs" ]; then
		execs="$(grep -o '^#[0-9]*' "$log" | tail -1 | tr -d '#')"
	fi
	# the corpus as libFuzzer last reported it: units/size
	units="$(grep -o "corp: [0-9]*/[0-9]*[a-zA-Z]*" "$log" | tail -1 | sed "s/corp: //")"
	if [ "$status" -ne 0 ]; then
		failed+=("$target")
		tail -n 40 "$log" >&2
		summary+=("$target ${seconds}s execs=${execs:-?} corpus=$units FAILED (exit $status)")
	else
		summary+=("$target ${seconds}s execs=${execs:-?} corpus=$units ok")
	fi
done

printf '%s\n' "${summary[@]}"
if [ "${#failed[@]}" -gt 0 ]; then
	echo "run.sh: crashes in: ${failed[*]} (inputs under fuzz/artifacts/)" >&2
	exit 1
fi
