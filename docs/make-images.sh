#!/bin/sh
# Makes the README's pictures in docs/images/ from built-in models and the shared test models.
#
#   docs/make-images.sh                  # uses target/release/inkshade (built if missing)
#   INKSHADE=target/debug/inkshade MODELS=/path/to/models docs/make-images.sh
#
# MODELS is the folder of the shared test models (featuretype.STL, stanford-bunny.obj,
# spot/, suzanne.obj, ...); default: $INKSHADE_MODELS, else /work/shared/models. Every image
# is kept under 200 KB. The commands are the README's recipes, one per picture.
set -eu

cd "$(dirname "$0")/.."
INKSHADE=${INKSHADE:-target/release/inkshade}
MODELS=${MODELS:-${INKSHADE_MODELS:-/work/shared/models}}
OUT=docs/images
if [ ! -x "$INKSHADE" ]; then
    cargo build --release -p inkshade
fi
if [ ! -d "$MODELS" ]; then
    echo "make-images: no models folder $MODELS; set MODELS=..." >&2
    exit 1
fi
mkdir -p "$OUT"
run() {
    echo "+ inkshade $*" >&2
    "$INKSHADE" --force "$@"
}

# The strip at the top: toon + lines, a technical drawing, a turntable frame.
run render "$MODELS/stanford-bunny.obj" --size 360x300 -q -o "$OUT/strip-toon.png"
run render "$MODELS/featuretype.STL" --hidden-lines dashed --size 360x300 -q -o "$OUT/strip-cad.svg"
rm -rf "$OUT/spin-frames"
run turntable "$MODELS/spot/spot_triangulated.obj" --frames 8..9 --total 24 --size 360x300 -q \
    -o "$OUT/spin-frames/"
mv "$OUT/spin-frames/frame_0008.png" "$OUT/strip-turntable.png"
rm -rf "$OUT/spin-frames"

# Recipes.
run render "$MODELS/featuretype.STL" --hidden-lines dashed --size 480x360 -q -o "$OUT/cad.svg"
run render "$MODELS/spot/spot_triangulated.obj" --style bands3 --size 400x320 -q -o "$OUT/three-tones.png"
run render "$MODELS/stanford-bunny.obj" --style ink --size 400x320 -q -o "$OUT/manga.png"
run turntable "$MODELS/featuretype.STL" --frames 16 --fps 12 --size 240x180 -q -o "$OUT/turntable.gif"
run render "$MODELS/suzanne.obj" --svg-plotter --size 400x320 -q -o "$OUT/plotter.svg"
rm -rf "$OUT/batch"
run render knot sphere torus cube --size 160x160 -q -o "$OUT/batch/"
# Shading-normal smoothing on a scan: before (the paper's per-pixel normals) and after.
run render "$MODELS/stanford-bunny.obj" --smooth-shading 0 --min-highlight 0 --no-lines --size 320x260 -q -o "$OUT/smooth-off.png"
run render "$MODELS/stanford-bunny.obj" --no-lines --smooth-shading 0.02 --min-highlight 6 --size 320x260 -q -o "$OUT/smooth-on.png"

# Keep every picture small.
status=0
for f in "$OUT"/*.png "$OUT"/*.svg "$OUT"/*.gif "$OUT"/batch/*.png; do
    size=$(wc -c < "$f")
    if [ "$size" -ge 204800 ]; then
        echo "make-images: $f is $size bytes, over 200 KB" >&2
        status=1
    fi
done
exit $status
