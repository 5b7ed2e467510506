"""``python3 -m armdyn.ros.package``: print the directory of the ``armdyn`` ROS package."""

from armdyn.ros import package_path

if __name__ == "__main__":
    print(package_path())
