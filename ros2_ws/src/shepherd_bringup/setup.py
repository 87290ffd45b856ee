from setuptools import find_packages, setup

package_name = "shepherd_bringup"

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
    description="Main-job launcher and ROS/evaluator agreement of shepherd.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "run_episode = shepherd_bringup.launcher:main",
            "agreement = shepherd_bringup.agreement:main",
            "twin = shepherd_bringup.twin:main",
        ],
    },
)
