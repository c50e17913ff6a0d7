#!/usr/bin/env bash
# The installed client, as a consumer outside this tree sees it: `cmake --install
# --component client` into a fresh prefix must give headers that include only each
# other and gRPC/protobuf/Abseil, a library and package that bring neither libtorch nor
# FAISS, and a CMake package and a pkg-config file that examples/vehicle builds
# against; the example must then localize a scan against a real radarplace-server.
#   install_test.sh SOURCE_DIR BUILD_DIR WORK_DIR
set -euo pipefail
SOURCE="$1" BUILD="$2" WORK="$3"
PREFIX="$WORK/prefix"
fail() { echo "install_test: $*" >&2; exit 1; }
rm -rf "$WORK"
mkdir -p "$WORK"

# --- install ------------------------------------------------------------------------
cmake --install "$BUILD" --prefix "$PREFIX" --component client >"$WORK/install.log"
find "$PREFIX" -type f -o -type l | sed "s|^$PREFIX/||" | sort >"$WORK/files.txt"
for want in bin/radarplace-client bin/radarplace-health-probe \
            include/radarplace/client/radarplace_client.h include/radarplace/lib/radar/foray.h \
            include/radarplace/v1/map.pb.h include/radarplace/v1/map.grpc.pb.h \
            share/radarplace/proto/radarplace/v1/map.proto; do
  grep -qx "$want" "$WORK/files.txt" || fail "not installed: $want"
done
for pattern in 'libradarplace_client\.so$' 'libradarplace_client\.so\.[0-9.]*$' \
               'cmake/radarplace_client/radarplace_client-config\.cmake$' \
               'cmake/radarplace_client/radarplace_client-targets\.cmake$' \
               'pkgconfig/radarplace_client\.pc$'; do
  grep -qE "^lib[^ ]*/$pattern" "$WORK/files.txt" || fail "not installed: lib*/$pattern"
done
# Only the client: nothing of the server, the trainer or the static build libraries.
if grep -E 'radarplace-server|bin/radarplace$|\.a$' "$WORK/files.txt"; then
  fail "the client component installs more than the client"
fi
LIB=$(dirname "$(grep -E '/libradarplace_client\.so$' "$WORK/files.txt")")

# --- self-contained, thin headers ------------------------------------------------------
# Every project header an installed header includes is installed too, and none includes
# libtorch, FAISS or OpenCV (consumers would need their headers).
grep -rhoE '#include "[^"]+"' "$PREFIX/include" | sed -E 's/#include "(.*)"/\1/' | sort -u |
  while read -r inc; do
    case "$inc" in
      client/*|lib/*) [ -f "$PREFIX/include/radarplace/$inc" ] || fail "$inc is included but not installed" ;;
      radarplace/*) [ -f "$PREFIX/include/$inc" ] || fail "$inc is included but not installed" ;;
    esac
  done
if grep -rlE '#include [<"](torch|ATen|c10|faiss|opencv2)/' "$PREFIX/include"; then
  fail "installed headers include libtorch, FAISS or OpenCV"
fi

# --- no libtorch, no FAISS for consumers -------------------------------------------------
bash "$SOURCE/tests/client/link_check.sh" "$PREFIX/$LIB/libradarplace_client.so" \
  "$PREFIX/bin/radarplace-client"
targets="$PREFIX/$LIB/cmake/radarplace_client/radarplace_client-targets.cmake"
grep -q 'add_library(radarplace::client SHARED IMPORTED)' "$targets" || fail "no radarplace::client in $targets"
interface=$(grep 'INTERFACE_LINK_LIBRARIES' "$targets")
grep -q 'gRPC::grpc++' <<<"$interface" || fail "radarplace::client does not bring gRPC: $interface"
if grep -iE 'torch|faiss|c10|opencv|openblas' <<<"$interface"; then
  fail "radarplace::client passes libtorch/FAISS/OpenCV on to its consumers"
fi
export PKG_CONFIG_PATH="$PREFIX/$LIB/pkgconfig"
pc_libs=$(pkg-config --libs radarplace_client) || fail "pkg-config cannot resolve radarplace_client"
pc_cflags=$(pkg-config --cflags radarplace_client)
grep -q -- "include/radarplace" <<<"$pc_cflags" || fail "pkg-config --cflags lacks the include dir: $pc_cflags"
if grep -iE 'torch|faiss|opencv' <<<"$pc_libs"; then fail "pkg-config --libs brings $pc_libs"; fi
[ "$(pkg-config --modversion radarplace_client)" = "$(sed -nE 's/^set\(PACKAGE_VERSION "([^"]+)"\)$/\1/p' \
  "$PREFIX/$LIB/cmake/radarplace_client/radarplace_client-config-version.cmake")" ] ||
  fail "pkg-config and CMake package versions differ"

# --- the example, against the installed package: CMake, then pkg-config ---------------
launcher=()
command -v ccache >/dev/null && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
cmake -S "$SOURCE/examples/vehicle" -B "$WORK/example" -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_PREFIX_PATH="$PREFIX" "${launcher[@]}" >"$WORK/example-configure.log" 2>&1 ||
  { cat "$WORK/example-configure.log"; fail "examples/vehicle does not configure"; }
cmake --build "$WORK/example" >"$WORK/example-build.log" 2>&1 ||
  { tail -30 "$WORK/example-build.log"; fail "examples/vehicle does not build"; }
VEHICLE="$WORK/example/radarplace-vehicle"
# What a consumer ends up loading: the client library, gRPC and friends, no libtorch/FAISS.
# (Output captured first: with pipefail, grep -q closing the pipe early fails objdump.)
needed=$(objdump -p "$VEHICLE")
grep -q 'NEEDED *libradarplace_client\.so\.' <<<"$needed" || fail "the example does not load libradarplace_client"
bash "$SOURCE/tests/client/link_check.sh" "$VEHICLE"
# Built from the package alone: the example's objects saw no header of the source tree.
if grep -rq "$SOURCE/client\|$SOURCE/lib" "$WORK/example/CMakeFiles/radarplace-vehicle.dir/flags.make"; then
  fail "examples/vehicle compiled against the source tree"
fi
# shellcheck disable=SC2086
c++ -std=c++17 -O1 "$SOURCE/examples/vehicle/vehicle.cc" -o "$WORK/vehicle-pc" $pc_cflags $pc_libs ||
  fail "examples/vehicle does not build with pkg-config's flags"
LD_LIBRARY_PATH="$PREFIX/$LIB" "$WORK/vehicle-pc" --help >"$WORK/help.txt" &&
  grep -q '^usage: radarplace-vehicle' "$WORK/help.txt" || fail "the pkg-config build does not run"

# --- usage and a clean error without a server ------------------------------------------
set +e
"$VEHICLE" >"$WORK/usage.txt" 2>&1; rc=$?
set -e
[ $rc -eq 2 ] && grep -q '^usage: radarplace-vehicle' "$WORK/usage.txt" &&
  grep -q 'is required' "$WORK/usage.txt" || fail "no usage error without arguments (rc $rc)"
free_port() { /usr/bin/python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'; }
FIXTURE="$BUILD/test-fixtures/tiny-model"
bash "$SOURCE/tests/common/tiny_model.sh" "$BUILD" "$FIXTURE"
nowhere="127.0.0.1:$(free_port)"
set +e
timeout 60 "$VEHICLE" --target "$nowhere" --route r --foray "$FIXTURE/sim/query" >"$WORK/nowhere.txt" 2>&1; rc=$?
set -e
[ $rc -eq 1 ] && grep -q 'UNAVAILABLE' "$WORK/nowhere.txt" && grep -q "$nowhere" "$WORK/nowhere.txt" ||
  { cat "$WORK/nowhere.txt"; fail "no clean UNAVAILABLE error naming $nowhere (rc $rc)"; }

# --- against a real server --------------------------------------------------------------
TARGET="127.0.0.1:$(free_port)"
mkdir -p "$WORK/routes"
"$BUILD/server/radarplace-server" --model-dir "$FIXTURE/model" --data-dir "$WORK/routes" \
  --listen "$TARGET" >"$WORK/server.log" 2>&1 &
SERVER_PID=$!
trap 'kill -TERM $SERVER_PID 2>/dev/null; wait $SERVER_PID 2>/dev/null || true' EXIT
t0=$(date +%s)
until "$PREFIX/bin/radarplace-health-probe" --target "$TARGET" --timeout 1 >/dev/null 2>&1; do
  kill -0 $SERVER_PID 2>/dev/null || { tail -20 "$WORK/server.log"; fail "radarplace-server exited"; }
  [ $(( $(date +%s) - t0 )) -lt 300 ] || fail "radarplace-server not SERVING after 300 s"
  sleep 0.2
done
# Generous deadlines: under `ctest -j` on a busy machine an embedding can take seconds.
"$PREFIX/bin/radarplace-client" --deadline 120 teach --target "$TARGET" --route vehicle-test \
  --foray "$FIXTURE/sim/map" --run-name map --prepare crop >"$WORK/teach.log" 2>&1 ||
  { tail -20 "$WORK/teach.log"; fail "the installed radarplace-client cannot teach"; }
index=2
"$VEHICLE" --target "$TARGET" --route vehicle-test --foray "$FIXTURE/sim/query" --index $index --deadline 120 \
  >"$WORK/vehicle.txt" 2>&1 || { cat "$WORK/vehicle.txt"; fail "the example failed against the server"; }
cat "$WORK/vehicle.txt"
# The server answered this scan (its timestamp, echoed), from this route's teach run, with
# a place the route has, as a Cartesian image (16 kB and its 4.8 kB Scan Context, not a
# polar sweep).
timestamp=$(awk -v n=$((index + 1)) 'NR == n { print $1 }' "$FIXTURE/sim/query/radar.timestamps")
places=$(grep -c . "$FIXTURE/sim/map/radar.timestamps")
grep -qE "^scan $index at $timestamp us, sent [0-9]+ bytes \(cartesian\) to $TARGET" "$WORK/vehicle.txt" ||
  fail "the answer is not for scan $index ($timestamp)"
sent=$(sed -nE 's/.* sent ([0-9]+) bytes.*/\1/p' "$WORK/vehicle.txt")
[ "$sent" -lt 30000 ] || fail "sent $sent bytes: not a prepared Cartesian image"
place=$(sed -nE 's/^route vehicle-test: place ([0-9]+) of run map .*/\1/p' "$WORK/vehicle.txt")
[ -n "$place" ] && [ "$place" -lt "$places" ] || fail "no place of route vehicle-test (of $places) in the answer"
echo "install_test: ok (prefix $PREFIX, $(wc -l <"$WORK/files.txt") files)"
