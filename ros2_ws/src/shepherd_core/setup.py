"""shepherd_core: the ROS-free core. `pip install -e .` alone installs it (no ROS needed);
colcon builds it as an ament_python package for the ROS nodes."""

from glob import glob

from setuptools import find_packages, setup

package_name = "shepherd_core"

setup(
    name=package_name,
    version="0.2.0",
    packages=find_packages(exclude=["test", "tests"]),
    package_data={package_name: ["config/*.yaml", "studies/sincro_reference/*.json"]},
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        ("share/" + package_name + "/config", sorted(glob(package_name + "/config/*.yaml"))),
    ],
    python_requires=">=3.10",
    install_requires=["numpy", "numba", "pyyaml", "gymnasium", "pettingzoo", "torch", "matplotlib", "tqdm"],
    zip_safe=False,
    maintainer="shepherd maintainers",
    maintainer_email="shepherd@example.com",
    description=(
        "ROS-free core of shepherd: physics, target selection, controllers, Gymnasium env, training and evaluation."
    ),
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "shepherd-evaluate = shepherd_core.evaluation.evaluate:main",
            "shepherd-train = shepherd_core.learn.ppo:main",
        ],
    },
)
