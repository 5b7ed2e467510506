#!/usr/bin/env bash
# Install Debian's ROS 1 (ros_comm 1.15: rospy, rosmaster, roslaunch, sensor_msgs, std_msgs) and
# make its Python modules importable from the python3 that runs armdyn.
#
#   sudo bash scripts/install_ros.sh            # as root (apt-get)
#   PYTHON=/path/to/python3 bash scripts/install_ros.sh
#
# Debian installs the modules for its own /usr/bin/python3. armdyn runs on another interpreter
# (a venv or pyenv) with its own numpy, so this script links the ROS modules and the Python
# packages they depend on into one directory and names that directory in a .pth file of the
# interpreter: a .pth entry is appended at the END of sys.path, so the interpreter's own packages
# (numpy above all) still win. Never put /usr/lib/python3/dist-packages on PYTHONPATH: Debian's
# numpy would shadow the interpreter's.
set -euo pipefail

PYTHON="${PYTHON:-python3}"
PKGS=(python3-rospy python3-roslaunch python3-sensor-msgs python3-std-msgs)
LINKS="${ARMDYN_ROS_PYTHON_DIR:-/opt/armdyn/ros-python}"
DIST=/usr/lib/python3/dist-packages

export DEBIAN_FRONTEND=noninteractive
if ! dpkg -s "${PKGS[@]}" >/dev/null 2>&1; then
    apt-get update -qq
    apt-get install -y -qq --no-install-recommends "${PKGS[@]}"
fi

# the Debian python3-* packages the ROS ones need, and the top-level modules they install
python_deps() {
    apt-cache depends --recurse --no-recommends --no-suggests --no-conflicts --no-breaks \
        --no-replaces --no-enhances "${PKGS[@]}" 2>/dev/null \
    | sed -n 's/^\(  Depends: \)\{0,1\}\(python3-[A-Za-z0-9.+-]*\).*/\2/p' \
    | sed 's/:.*//' | sort -u
}
deps=$(python_deps)
if [ -z "$deps" ]; then            # no package lists (installed earlier, lists cleaned since)
    apt-get update -qq
    deps=$(python_deps)
fi
mkdir -p "$LINKS"
for p in $deps; do
    dpkg -s "$p" >/dev/null 2>&1 || continue
    dpkg -L "$p" | sed -n "s#^$DIST/\([^/]*\)\$#\1#p" | while read -r top; do
        case "$top" in
            __pycache__|*.egg-info|*.dist-info|*.pth) continue ;;
        esac
        ln -sfn "$DIST/$top" "$LINKS/$top"
    done
done

site=$("$PYTHON" -c 'import site, sys; print(site.getsitepackages()[0])')
echo "$LINKS" > "$site/armdyn-ros.pth"
"$PYTHON" -c 'import rospy, roslaunch, rosmaster, sensor_msgs.msg, std_msgs.msg, numpy; print(f"ROS 1 ready: rospy {rospy.__file__}, numpy {numpy.__version__} from {numpy.__file__}")'
