#!/bin/sh
# The installed CLI finds its data beside itself: `cmake --install` puts the build into a
# temporary prefix P outside the source and build trees, and P/bin/damprig, run from a folder
# outside them too, prints its version, generates a recording and analyses it with the built-in
# profile and with the shipped one (P/share/damprig/configs). The report's renderer is looked
# up in P/share/damprig/web, never in the tree it was built from: a copy of the binary without
# that folder names the missing file there, and, where node and Chromium exist, the installed
# CLI renders a report's charts as SVG.
set -eu
cmake="$1"; build="$2"; src="$3"
tmp="$(mktemp -d "${TMPDIR:-/tmp}/damprig-install.XXXXXX")"
trap 'rm -rf "$tmp"' EXIT
for tree in "$src" "$build"; do
  case "$tmp/" in
    "$tree"/*) echo "install_check: $tmp lies inside $tree; set TMPDIR elsewhere" >&2; exit 1 ;;
  esac
done
unset DAMPRIG_WEB_DIR

prefix="$tmp/prefix"
"$cmake" --install "$build" --prefix "$prefix" > "$tmp/install.log"
for f in bin/damprig share/damprig/configs/analysis/chung2023.toml \
  share/damprig/configs/scenes/chung2023.toml share/damprig/configs/campaigns/demo_bench.toml \
  share/damprig/web/render_png.mjs share/damprig/web/lib/chromium.mjs \
  share/damprig/web/node_modules/playwright-core/package.json \
  share/doc/damprig/README.md share/doc/damprig/docs/user-guide.md; do
  if [ ! -e "$prefix/$f" ]; then echo "install_check: $prefix/$f was not installed" >&2; exit 1; fi
done
cli="$prefix/bin/damprig"
if ldd "$cli" | grep 'not found'; then
  echo "install_check: the installed damprig misses shared libraries" >&2; exit 1
fi

mkdir "$tmp/work"
cd "$tmp/work"
"$cli" version
"$cli" -q generate -o run.h5 --rpm 600 --teeth 31 --duration 12
"$cli" -q analyze run.h5 -o builtin.json
"$cli" -q analyze run.h5 --profile "$prefix/share/damprig/configs/analysis/chung2023.toml" \
  -o shipped.json
for f in builtin.json shipped.json; do
  if ! grep -q '"recordings"' "$f"; then echo "install_check: $f holds no analysis" >&2; exit 1; fi
done

# A binary outside the build tree looks for the renderer beside itself only.
mkdir -p "$tmp/bare/bin"
cp "$cli" "$tmp/bare/bin/damprig"
if "$tmp/bare/bin/damprig" -q report run.h5 -o bare.html --svg bare_svg 2> bare.err; then
  echo "install_check: report --svg ran without an installed renderer" >&2; exit 1
fi
if ! grep -q "$tmp/bare/share/damprig/web/render_png.mjs" bare.err; then
  echo "install_check: the renderer was not looked up beside the executable:" >&2
  cat bare.err >&2; exit 1
fi

if command -v node > /dev/null && [ -x /usr/bin/chromium ]; then
  "$cli" -q report run.h5 -o report.html --svg svg
  if ! ls svg/*.svg > /dev/null 2>&1; then
    echo "install_check: the installed report --svg wrote no SVG" >&2; exit 1
  fi
else
  echo "install_check: node or /usr/bin/chromium missing; the installed SVG rendering was not run"
fi
echo "install_check: the installed damprig runs from $prefix"
