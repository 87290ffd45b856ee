from setuptools import find_packages, setup

package_name = "shepherd_sim"

setup(
    name=package_name,
    version="0.2.0",
    packages=find_packages(exclude=["test", "tests"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=False,
    maintainer="shepherd maintainers",
    maintainer_email="shepherd@example.com",
    description=(
        "ROS 2 side of the simulation: the world node, its lockstep/realtime scheduling, the topic contract, "
        "message/array conversions and views."
    ),
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "info = shepherd_sim.cli_info:main",
            "world = shepherd_sim.world_node:main",
            "pose_bridge = shepherd_sim.pose_bridge:main",
            "estop = shepherd_sim.estop:main",
            "robot_sim = shepherd_sim.robot_sim:main",
            "target_driver = shepherd_sim.target_driver:main",
        ],
    },
)
