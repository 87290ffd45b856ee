from glob import glob

from setuptools import find_packages, setup

package_name = 'shepherd_sim'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test', 'tests']),
    package_data={package_name: ['config/*.yaml']},
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', sorted(glob(package_name + '/config/*.yaml'))),
    ],
    install_requires=['setuptools'],
    zip_safe=False,
    maintainer='shepherd maintainers',
    maintainer_email='shepherd@example.com',
    description='Simulation side of the shepherd stack (swarm, herders, cluttered environment).',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'info = shepherd_sim.cli_info:main',
            'recorder = shepherd_sim.recorder_node:main',
            'replay = shepherd_sim.replay_node:main',
            'world = shepherd_sim.world_node:main',
            'run_episode = shepherd_sim.launcher:main',
        ],
    },
)
