#!/usr/bin/env bash
# CQL steps/s of skyrelay (bench_cql) and of the same loop in Debian's PyTorch, side by
# side, on the same two cores and OpenBLAS kernels (OpenBLAS's choice, or OPENBLAS_CORETYPE
# when set), with 1 torch thread: skyrelay on its two lanes (BLAS at 1 thread) and on one
# lane with 2 BLAS threads; PyTorch on 1 and on 2 BLAS threads, the better one its figure.
# Usage: benchmarks/cql_vs_pytorch.sh [build-dir]
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
build="${1:-build}"
py=/usr/bin/python3
[[ -x $py ]] || py=python3
echo "== skyrelay (bench_cql)"
"$build/benchmarks/bench_cql" --benchmark_filter='BM_CqlStep' --benchmark_counters_tabular=true
echo "== PyTorch ($py)"
OPENBLAS_NUM_THREADS=2 OMP_NUM_THREADS=1 "$py" benchmarks/cql_vs_pytorch.py --seconds 5
