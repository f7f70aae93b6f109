"""ament_python package of the node graph; `ros2 run knee_sim_ros <node>` finds the nodes in lib/."""
from glob import glob

from setuptools import find_packages, setup

PACKAGE = 'knee_sim_ros'

setup(
    name=PACKAGE,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + PACKAGE]),
        ('share/' + PACKAGE, ['package.xml']),
        ('share/' + PACKAGE + '/config', glob('config/*.yaml')),
    ],
    install_requires=['setuptools', 'knee_wear_core'],
    zip_safe=False,
    maintainer='knee-sim developers',
    maintainer_email='dev@knee-sim.invalid',
    description='ROS 2 replay, contact and wear nodes for knee experiments.',
    license='Apache-2.0',
    python_requires='>=3.10',
    entry_points={
        'console_scripts': [
            'knee-sim = knee_sim_ros.cli:console_main',
            'replay_node = knee_sim_ros.nodes.replay_node:main',
            'contact_node = knee_sim_ros.nodes.contact_node:main',
            'wear_node = knee_sim_ros.nodes.wear_node:main',
            'live_bridge = knee_sim_ros.live.bridge:main',
        ],
    },
)
