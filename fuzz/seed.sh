#!/bin/sh
# Seeds fuzz/corpus/<target>/ from tests/data (small files whole, large ones cut to their
# first 16 KiB so libFuzzer's inputs stay short) and from the regression inputs.
set -e
cd "$(dirname "$0")"
D=../tests/data
R=../crates/vrt-core/tests/fuzz_regressions
seed() { # target file...
    t=$1; shift
    mkdir -p corpus/$t
    for f in "$@"; do
        [ -f "$f" ] || continue
        b=$(basename "$f")
        if [ "$(wc -c < "$f")" -gt 65536 ]; then head -c 16384 "$f" > corpus/$t/$b.head; else cp "$f" corpus/$t/$b; fi
    done
    [ -d $R/$t ] && cp $R/$t/* corpus/$t/ 2>/dev/null || true
}
seed mrc $D/EMD-3197.map $D/h2o-elf-nstart-origin.mrc $D/h2o-elf-nstart-skwtrn.ccp4 $D/3pqr.ccp4.gz $D/EMD-3001.map
seed dx $D/test.dx $D/mapskewed.dx $D/test.dx.gz $D/esp.dx
seed cube $D/h2o-elf.cube $D/benzene-homo.cube $D/3ek3-2fofc.cub
seed nrrd $D/BallBinary30x30x30.nrrd $D/BallBinary30x30x30.nhdr $D/brain1_image.nrrd
seed obj $D/meshes/1crn.obj $D/meshes/bunny_npm.obj $D/meshes/spot_triangulated.obj
seed scene_file $D/scenes/*.toml
seed pdb $D/3pqr.pdb
seed mmcif $D/3ek3.cif
seed assembly $D/1U19.cif $D/3ek3.cif
mkdir -p corpus/selection; [ -d $R/selection ] && cp $R/selection/* corpus/selection/ 2>/dev/null || true
# raw: the first 6 bytes are the layout (see fuzz_targets/raw.rs): 16^3 u8 + the Bucky voxels.
mkdir -p corpus/raw
{ printf '\017\017\017\000\000\000'; head -c 4096 $D/Bucky.raw; } > corpus/raw/bucky16
[ -d $R/raw ] && cp $R/raw/* corpus/raw/ 2>/dev/null || true
# A small valid cube (2x2x2, bohr) so the cube target starts from a file that loads.
printf 'tiny cube\nseed\n    1    0.000000    0.000000    0.000000\n    2    0.200000    0.000000    0.000000\n    2    0.000000    0.200000    0.000000\n    2    0.000000    0.000000    0.200000\n    8    0.000000    0.100000    0.100000    0.100000\n 1.0E-01 2.0E-01 3.0E-01 4.0E-01 5.0E-01 6.0E-01\n 7.0E-01 8.0E-01\n' > corpus/cube/tiny.cube
