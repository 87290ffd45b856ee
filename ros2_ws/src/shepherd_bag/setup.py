from setuptools import find_packages, setup

package_name = "shepherd_bag"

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
    description="MCAP recorder, replay and offline analysis of shepherd runs.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "recorder = shepherd_bag.recorder_node:main",
            "replay = shepherd_bag.replay_node:main",
            "analyze = shepherd_bag.analyze:main",
        ],
    },
)
