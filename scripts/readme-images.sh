#!/bin/sh
# Makes the README's pictures (docs/images/) with the README's own commands, at 512 x 512 so the
# page stays small. Run from the top of a built clone: scripts/readme-images.sh [build/cli/pointvis]
set -eu
B=${1:-build/cli/pointvis}
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
mkdir -p docs/images
echo '{"width":512,"height":512,"eye":[0.3,0.2,0.3],"target":[0,0.12,0],"fov_y_deg":40}' > "$out/cam.json"
echo '[{"width":512,"height":512,"eye":[0,0.15,0.45],"target":[0,0.12,0]},
       {"width":512,"height":512,"eye":[0.45,0.15,0],"target":[0,0.12,0]},
       {"width":512,"height":512,"eye":[0,0.15,-0.45],"target":[0,0.12,0]},
       {"width":512,"height":512,"eye":[-0.45,0.15,0],"target":[0,0.12,0]}]' > "$out/cams.json"
"$B" render data/dragon_res2.ply -o docs/images/dragon.png --size 512x512 -q
"$B" render data/dragon_res2.ply -o docs/images/height.png --size 512x512 --color-by y -q
"$B" visible data/dragon_res2.ply --camera "$out/cam.json" --mask "$out/mask.txt" --preview docs/images/preview.png -q
"$B" render data/dragon_res2.ply -o docs/images/seen.png --size 512x512 --color-by visible --mask "$out/mask.txt" \
  --eye -0.25,0.25,0.4 -q
"$B" visible data/dragon_res2.ply --cameras "$out/cams.json" --view-count "$out/counts.ply" -q
"$B" render "$out/counts.ply" -o docs/images/counts.png --size 512x512 --color-by view_count -q
"$B" render data/spot.ply -o docs/images/spot.png --size 512x512 -q
echo "docs/images: dragon.png height.png preview.png seen.png counts.png spot.png"
