#!/usr/bin/env bash
# Build the interface packages of this folder into a venv whose ROS 2 comes from PyPI wheels
# (they do not carry tf2_msgs): the rosidl generators of the wheels generate the real type,
# the same bytes and type hash as a ROS 2 install's, so any ROS 2 node interoperates.
#     msgs/build.sh VENV
# Nothing is done when the venv already imports the type (a ROS 2 install, or built before).
set -euo pipefail
venv=$(cd "$1" && pwd)
here=$(cd "$(dirname "$0")" && pwd)
py="$venv/bin/python"
if "$py" -c 'import tf2_msgs.msg' 2>/dev/null; then
  exit 0
fi
command -v cmake >/dev/null || { echo "msgs/build.sh: cmake is needed to build tf2_msgs (apt-get install cmake)" >&2; exit 2; }
build=$(mktemp -d)
trap 'rm -rf "$build"' EXIT
echo "building tf2_msgs (TFMessage, from its definition, about 10 s) ..."
export AMENT_PREFIX_PATH="$venv" CMAKE_PREFIX_PATH="$venv" PATH="$venv/bin:$PATH"
if ! { cmake -S "$here/tf2_msgs" -B "$build" -DPython3_EXECUTABLE="$py" -DBUILD_TESTING=OFF \
         -DCMAKE_INSTALL_PREFIX="$venv" -DCMAKE_BUILD_TYPE=Release &&
       cmake --build "$build" -j 2 && cmake --install "$build"; } > "$build/log" 2>&1; then
  tail -40 "$build/log" >&2
  echo "msgs/build.sh: building tf2_msgs failed (the log above)" >&2
  exit 2
fi
"$py" -c 'from tf2_msgs.msg import TFMessage; TFMessage()' ||
  { echo "msgs/build.sh: tf2_msgs was built but does not import" >&2; exit 2; }
