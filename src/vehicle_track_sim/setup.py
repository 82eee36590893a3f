"""setuptools build of the vehicle_track_sim ament_python package.

The resource marker and package.xml go where ament_index and ``ros2 run`` look for them;
setup.cfg sends console scripts to lib/vehicle_track_sim.
"""
from setuptools import find_packages, setup

package_name = 'vehicle_track_sim'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
    ],
    maintainer='railcat maintainers',
    maintainer_email='maintainers@railcat.invalid',
    description='Pantograph, vehicle and ballasted/slab track with wheel-rail contact for railcat.',
    license='Apache-2.0',
    python_requires='>=3.11',
    entry_points={
        'console_scripts': [
            'vehicle_track_node = vehicle_track_sim.vehicle_track_node:main',
            'active_pantograph_node = vehicle_track_sim.active_pantograph_node:main',
        ],
    },
)
