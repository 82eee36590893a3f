"""setuptools build of the catenary_sim ament_python package.

The resource marker and package.xml go where ament_index and ``ros2 run`` look for them;
setup.cfg sends console scripts to lib/catenary_sim.
"""
from setuptools import find_packages, setup

package_name = 'catenary_sim'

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
    description='Nonlinear finite-element overhead contact line (messenger, contact wire, droppers, supports) for railcat.',
    license='Apache-2.0',
    python_requires='>=3.11',
    entry_points={
        'console_scripts': [
            'catenary_node = catenary_sim.catenary_node:main',
        ],
    },
)
