# SPDX-FileCopyrightText: 2026 snet_ros contributors
# SPDX-License-Identifier: Apache-2.0
"""Packaging for snet_ros (ament_python): works with ``colcon build`` and ``pip install -e .``."""

from glob import glob
import os

from setuptools import find_packages, setup

package_name = 'snet_ros'
here = os.path.dirname(os.path.abspath(__file__))


def _files(pattern):
    """Return files matching ``pattern`` relative to this file; [] when the folder is absent."""
    return sorted(
        os.path.relpath(path, here)
        for path in glob(os.path.join(here, pattern))
        if os.path.isfile(path)
    )


data_files = [
    ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
    ('share/' + package_name, ['package.xml']),
]
for folder, pattern in (('config', 'config/*.yaml'), ('launch', 'launch/*.py')):
    files = _files(pattern)
    if files:
        data_files.append((os.path.join('share', package_name, folder), files))

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test', 'test.*']),
    data_files=data_files,
    # the built-in photographs (CC0, licence in their SOURCE.md): pip and colcon install them
    package_data={'snet_ros.sim': ['textures/*.png', 'textures/SOURCE.md']},
    # rclpy and the msg packages come from ROS (or the ros-jazzy-* wheels that
    # scripts/setup.sh installs), so they are deliberately not listed here.
    install_requires=[
        'numpy',
        'scipy',
        'opencv-python-headless',
        'rosbags',
        'pymavlink',
        'matplotlib',
    ],
    # --scheduler (Dask distributed) for snet-experiment and replay; not needed otherwise
    extras_require={'cluster': ['dask[distributed]']},
    python_requires='>=3.11',
    # the photographs are read from files next to the code
    zip_safe=False,
    maintainer='snet_ros team',
    maintainer_email='snet-ros@example.com',
    description='Sensorimotor Network (SNet) image prediction as ROS 2 Jazzy nodes.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'sim = snet_ros.nodes.sim_node:main',
            'collector = snet_ros.nodes.collector_node:main',
            'learner = snet_ros.nodes.learner_node:main',
            'replay = snet_ros.tools.replay:main',
            'snet-demo = snet_ros.tools.demo:main',
            'snet-replay = snet_ros.tools.replay:main',
            'snet-experiment = snet_ros.tools.experiment:main',
            'snet-inspect = snet_ros.tools.inspect_model:main',
        ],
    },
)
