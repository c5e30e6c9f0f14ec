#!/usr/bin/env bash
# Link-time proof that no panic is reachable from the C API on a Cortex-M4F.
#
# Builds the thumbv7em-none-eabihf static library with the feature
# `panic-link-check` (its panic handler calls hst_ffi_panic_is_reachable,
# which nothing defines), then links it with rust-lld and --gc-sections,
# every exported hst_* function a root: the link succeeds only if no path
# from them reaches the panic handler. Both front ends (HST_ESTIMATOR_PAPER,
# HST_ESTIMATOR_KALMAN) are selected at run time by hst_config.estimator, so
# both are linked; the script checks that the Kalman filter is, and that the
# reference governor (hst_governor_step) and the driving functions
# (hst_driving_step) are. A negative
# control forces the handler in and must fail. Prints the text size of the linked API.
#
#   bash crates/hst-ffi/link-check.sh          (from anywhere in the repository)
set -euo pipefail
cd "$(dirname "$0")/../.."

target=thumbv7em-none-eabihf
dir=target/hst-ffi-link-check
cargo build -p hst-ffi --release --target "$target" --features panic-link-check \
    --target-dir "$dir" --locked
lib="$dir/$target/release/libhst_ffi.a"
lld="$(rustc --print sysroot)/lib/rustlib/$(rustc -vV | sed -n 's/^host: //p')/bin/rust-lld"

roots=()
for f in hst_controller_size hst_controller_align hst_error_name hst_config_default \
    hst_config_check hst_controller_init hst_controller_step hst_controller_step_capped \
    hst_controller_reset \
    hst_controller_status hst_controller_fault hst_governor_size hst_governor_align \
    hst_governor_config_default hst_governor_config_check hst_governor_init \
    hst_governor_step hst_governor_reset hst_driving_size hst_driving_align \
    hst_driving_config_default hst_driving_config_check hst_driving_init hst_driving_step \
    hst_driving_reset; do
    roots+=("--undefined=$f")
done
# every exported function of the library (in any module of src/) must be a
# root, and every root an exported function
exported=$(grep -rhoE '^pub .*extern "C" fn hst_[A-Za-z0-9_]+' crates/hst-ffi/src \
    | sed 's/.* fn //' | sort)
listed=$(printf '%s\n' "${roots[@]#--undefined=}" | sort)
if [ "$exported" != "$listed" ]; then
    echo "link-check.sh lists ${#roots[@]} functions, src/ exports $(wc -l <<<"$exported"):" >&2
    diff <(echo "$listed") <(echo "$exported") >&2 || true
    exit 1
fi

"$lld" -flavor gnu --gc-sections --entry=hst_controller_step "${roots[@]}" "$lib" \
    -o "$dir/api.elf"
echo "no reachable panic in the ${#roots[@]} exported functions"
# the linked symbols, read once: `nm | grep -q` under pipefail fails at
# random when grep exits at the first match while nm still writes (SIGPIPE)
symbols=$(nm "$dir/api.elf" 2>/dev/null || true)
# hst_controller_init takes the front end from the caller's hst_config (a
# run-time value), so the Kalman filter's step must be among the proven code
if ! grep -q 'DriveKalman' <<<"$symbols"; then
    echo "the Kalman front end is not in the linked API: the check does not cover it" >&2
    exit 1
fi
echo "the proven code includes the Kalman front end (hst_core::kalman::DriveKalman)"
# hst_governor_step runs the reference governor: its step must be proven too
if ! grep -q 'ReferenceGovernor' <<<"$symbols"; then
    echo "the reference governor is not in the linked API: the check does not cover it" >&2
    exit 1
fi
echo "the proven code includes the reference governor (hst_core::governor::ReferenceGovernor)"
# hst_driving_step runs the driving functions: their step must be proven too
if ! grep -q 'DrivingFunctions' <<<"$symbols"; then
    echo "the driving functions are not in the linked API: the check does not cover them" >&2
    exit 1
fi
echo "the proven code includes the driving functions (hst_core::driving::DrivingFunctions)"
size "$dir/api.elf" 2>/dev/null || true

# negative control: with the panic handler kept, the link must fail
handler=$(nm "$lib" 2>/dev/null | awk '/ T .*rust_begin_unwind$/ && !h {h = $3} END {print h}')
if [ -z "$handler" ] || "$lld" -flavor gnu --gc-sections --entry=hst_controller_step \
    "${roots[@]}" "--undefined=$handler" "$lib" -o "$dir/negative.elf" 2>/dev/null; then
    echo "the negative control linked: the check is broken" >&2
    exit 1
fi
echo "negative control: the kept panic handler does not link (as it must)"
