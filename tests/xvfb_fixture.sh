#!/bin/sh
# The X server fogview's tests share under CTest: `start DIR` runs Xvfb on a
# free display and writes its number to DIR/display; `stop DIR` ends it.
set -eu
dir=$2
mkdir -p "$dir"
case $1 in
start)
    rm -f "$dir/display"
    Xvfb -displayfd 3 -screen 0 640x480x24 -nolisten tcp 3>"$dir/display" >"$dir/xvfb.log" 2>&1 &
    echo $! >"$dir/xvfb.pid"
    for _ in $(seq 100); do
        [ -s "$dir/display" ] && exit 0
        sleep 0.1
    done
    echo "Xvfb did not start (see $dir/xvfb.log)" >&2
    exit 1
    ;;
stop)
    [ -f "$dir/xvfb.pid" ] && kill "$(cat "$dir/xvfb.pid")" 2>/dev/null || true
    rm -f "$dir/display" "$dir/xvfb.pid"
    ;;
*)
    echo "usage: $0 start|stop DIR" >&2
    exit 2
    ;;
esac
