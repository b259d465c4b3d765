#!/usr/bin/env bash
# The codec self-check behind scripts/run: the drone side (codec_selfcheck) on loopback ports, the user tools
# navdata_dump and pave_dump decoding it over the same sockets a drone uses, and a comparison of what was sent
# with what was decoded. Usage: codec_selfcheck.sh --bin DIR --frames N --packets N --out DIR
set -eo pipefail
bin="" frames=90 packets=400 out=""
while [ $# -gt 0 ]; do
  case "$1" in
    --bin) bin=$2; shift 2 ;;
    --frames) frames=$2; shift 2 ;;
    --packets) packets=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    *) echo "codec_selfcheck.sh: unknown option $1" >&2; exit 2 ;;
  esac
done
rm -rf "$out"
mkdir -p "$out/frames"
"$bin/codec_selfcheck" --seconds 30 --frames "$frames" --sent "$out/sent.jsonl" --ports-file "$out/ports.json" \
  2> "$out/drone.log" &
drone=$!
trap 'kill $drone 2>/dev/null || true' EXIT
for _ in $(seq 50); do [ -s "$out/ports.json" ] && break; sleep 0.1; done
read -r at nav video < <(/usr/bin/python3 -c "import json,sys; p=json.load(open(sys.argv[1])); print(p['at_port'], p['navdata_port'], p['video_port'])" "$out/ports.json")
echo "run: drone side on 127.0.0.1 (AT udp $at, navdata udp $nav, video tcp $video)"
echo "run: navdata_dump --live 127.0.0.1 --configure full --count $packets"
"$bin/navdata_dump" --live 127.0.0.1 --port "$nav" --at-port "$at" --configure full --count "$packets" --timeout 20 \
  > "$out/navdata.jsonl"
echo "run: pave_dump --live 127.0.0.1 --count $frames --decode $out/frames"
"$bin/pave_dump" --live 127.0.0.1 --port "$video" --count "$frames" --timeout 20 --decode "$out/frames" > "$out/video.jsonl"
kill $drone 2>/dev/null || true
wait $drone 2>/dev/null || true
exec /usr/bin/python3 "$(dirname "$0")/codec_selfcheck_report.py" "$out"
