#!/usr/bin/env bash
# The one prepared device check of issue "Generation throughput" (item 5), for a session that is lent
# a GPU machine (docs/performance.md, "On a GPU"): the kernel tests on every OpenCL device the machine
# has (NVIDIA's and PoCL on its CPU), then bench/swim.py and bench/generation.py on the GPU and on
# PoCL, side by side on that one machine.  Everything goes to $OUT (or /tmp/gpu-check).
#
# That machine has no pyopencl and no PoCL and cannot reach a package index, so they travel, ignored by
# git, in .whl/ (64 MiB in all with the working tree, which is about 20 MiB):
#   echo /.whl/ >> .git/info/exclude
#   pip download --no-deps --only-binary=:all: --python-version 3.12 --implementation cp \
#       --platform manylinux_2_28_x86_64 --platform manylinux_2_17_x86_64 --platform manylinux2014_x86_64 \
#       -d .whl pyopencl==2026.1.5 pytools==2026.1.1 platformdirs==4.15.1 siphash24==1.9 tomli_w==1.2.0
#   # PoCL's wheel is 58 MB; as an xz tarball of its files without the pre-AVX2 kernel libraries, 28 MB:
#   pip download --no-deps --only-binary=:all: -d /tmp/w pocl-binary-distribution==3.0
#   (mkdir /tmp/pw && cd /tmp/pw && unzip -q /tmp/w/pocl_binary_distribution-3.0-*.whl &&
#    rm -f pocl_binary_distribution/.libs/share/pocl/kernel-x86_64-unknown-linux-gnu-{sse2,ssse3,sse41,avx,avx_f16c,avx_fma4}.bc &&
#    tar cf - . | xz -9 -T2 > "$OLDPWD/.whl/pocl.tar.xz")
# then, with the device tool:  run(command="bash bench/gpu_check.sh", carry=[".whl"], timeout_s=540)
set -uo pipefail
OUT=${OUT:-/tmp/gpu-check}
SITE=/tmp/site
mkdir -p "$OUT" "$SITE" /tmp/icd
log() { echo "== $*" | tee -a "$OUT/summary.txt"; }

if ls .whl/*.whl >/dev/null 2>&1; then
    python3 -m pip install -q --no-index --no-deps --no-compile --no-cache-dir --upgrade --target "$SITE" .whl/*.whl
fi
[ -f .whl/pocl.tar.xz ] && tar xJf .whl/pocl.tar.xz -C "$SITE"
export PYTHONPATH="$SITE:$PWD" PYTHONUNBUFFERED=1
# The ICD loader inside pyopencl's wheel finds PoCL in its own folder (pocl.icd beside libpocl, from the
# tarball) and reads OCL_ICD_VENDORS instead of /etc/OpenCL/vendors: NVIDIA's library is named there.
cp /etc/OpenCL/vendors/*.icd /tmp/icd/ 2>/dev/null
if ! grep -qs nvidia /tmp/icd/*.icd; then
    nv=$(ls /usr/local/nvidia/lib64/libnvidia-opencl.so.1 /usr/local/nvidia/lib/libnvidia-opencl.so.1 \
            /usr/lib/x86_64-linux-gnu/libnvidia-opencl.so.1 /usr/lib64/libnvidia-opencl.so.1 2>/dev/null | head -1)
    [ -n "$nv" ] && echo "$nv" > /tmp/icd/nvidia.icd
fi
export OCL_ICD_VENDORS=/tmp/icd
log "machine"; (nvidia-smi -L; nproc; python3 --version; cat /tmp/icd/*.icd) 2>&1 | tee -a "$OUT/summary.txt"
log "devices"; python3 -m animat_cl.cli devices 2>&1 | tee -a "$OUT/summary.txt"
gpu=$(python3 -m animat_cl.cli devices 2>/dev/null | grep -i -m1 nvidia | cut -d' ' -f1)
if [ -z "$gpu" ]; then log "no NVIDIA OpenCL device: stopping"; exit 1; fi

log "kernel tests on every device (kernel against the numpy reference, float64 and float32)"
timeout 240 python3 -m pytest -q -p no:cacheprovider tests/swim/test_kernel_vs_reference.py tests/swim/test_device_paths.py \
    tests/swim/test_kernel_args.py tests/swim/test_float32.py tests/swim/test_hand_physics.py tests/swim/test_physics.py \
    tests/swim/test_launch_split.py tests/swim/test_evolved_bodies.py tests/swim/test_fold_kernel.py \
    tests/swim/test_lanes.py 2>&1 | tee "$OUT/tests.txt" | tail -15 | tee -a "$OUT/summary.txt"

for dev in "$gpu" pocl; do
    log "bench/swim.py --device $dev"
    timeout 120 python3 bench/swim.py --device "$dev" --repeat 2 2>&1 | tee -a "$OUT/swim.jsonl" | tail -2
done
for dev in "$gpu" pocl; do
    log "bench/generation.py --device $dev"
    timeout 120 python3 bench/generation.py --device "$dev" --repeat 1 --no-split --synthetic 0 2>&1 \
        | tee -a "$OUT/generation.jsonl" | tail -2
done
for dev in "$gpu" pocl; do
    log "bench/kernel_ab.py --lanes 0 8 --device $dev (paper seed 2's converged offspring: clone groups)"
    timeout 120 python3 bench/kernel_ab.py kernels kernels results/paper/paper/seed2.h5 --lanes 0 8 --repeat 2 \
        --device "$dev" 2>&1 | tee -a "$OUT/lanes.jsonl" | tail -1
done
log "done"
