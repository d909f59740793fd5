#!/bin/sh
# Under mpirun -np 2, `coverage batch` and `csfub precompute` must write what one
# process writes, byte for byte (index.csv: every column but the timing `seconds`).
# Usage: mpi_identity.sh <skyrelay> <mpirun>
set -eu
SKY="$1"
MPIRUN="$2"
ROOT=""
[ "$(id -u)" -eq 0 ] && ROOT="--allow-run-as-root"
MPI="$MPIRUN $ROOT --oversubscribe -np 2"
D=$(mktemp -d)
trap 'rm -rf "$D"' EXIT
fail() { echo "FAIL: $*"; exit 1; }

"$SKY" -q terrain synth --cols 64 --rows 56 --out "$D/t.tif"
cat > "$D/sites.csv" <<CSV
name,e_m,n_m,agl_m,tx_power_dbm,model
a,505000,795000,60,,
b,515000,785000,100,30,deygout
c,520000,790000,40,,constant
d,510000,781000,120,,
e,502000,798000,80,,rma-av
CSV
B="coverage batch --terrain $D/t.tif --sites $D/sites.csv --radius-m 6000"
"$SKY" -q $B --out "$D/one"
$MPI "$SKY" -q $B --out "$D/two"
for f in a b c d e; do cmp "$D/one/$f.tif" "$D/two/$f.tif" || fail "batch $f.tif differs"; done
cut -d, -f1-5,7 "$D/one/index.csv" > "$D/one.idx"
cut -d, -f1-5,7 "$D/two/index.csv" > "$D/two.idx"
cmp "$D/one.idx" "$D/two.idx" || fail "batch index.csv differs"
[ "$(wc -l < "$D/two/index.csv")" -eq 6 ] || fail "index.csv of 2 ranks lacks rows"

cat > "$D/s.toml" <<TOML
name = "mpi"
[region]
centre_e_m = 512800.0
centre_n_m = 788800.0
width_m = 8000.0
height_m = 8000.0
[bs]
e_m = 510000.0
n_m = 786000.0
[terrain]
stack = "t.tif"
TOML
"$SKY" -q csfub precompute --scenario "$D/s.toml" --out "$D/one.csfub"
$MPI "$SKY" -q csfub precompute --scenario "$D/s.toml" --out "$D/two.csfub"
cmp "$D/one.csfub" "$D/two.csfub" || fail "csfub cache differs"

# --resume has no meaning across ranks: one error, exit 2, no output.
set +e
OUT=$($MPI "$SKY" -q csfub precompute --scenario "$D/s.toml" --resume --out "$D/three.csfub" 2>&1)
RC=$?
set -e
[ "$RC" -eq 2 ] || fail "--resume under mpirun: exit $RC, expected 2: $OUT"
echo "$OUT" | grep -q -- "--resume: not available under mpirun" || fail "--resume message: $OUT"
[ ! -e "$D/three.csfub" ] || fail "--resume under mpirun left a cache"

# An --out in a missing folder: rank 0 refuses it (before the ranks compute), exit 2.
set +e
OUT=$($MPI "$SKY" -q csfub precompute --scenario "$D/s.toml" --out "$D/missing/x.csfub" 2>&1)
RC=$?
set -e
[ "$RC" -eq 2 ] || fail "--out in a missing folder under mpirun: exit $RC, expected 2: $OUT"
echo "$OUT" | grep -q "rank 0 of 2: .*missing/x.csfub: output directory .* does not exist" || fail "--out message: $OUT"
echo "mpi identity: batch (5 sites) and csfub cache identical on 1 and 2 ranks"
