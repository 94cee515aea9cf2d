from glob import glob

from setuptools import find_packages, setup

package_name = 'biped_ros'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/launch', glob('launch/*.launch.py')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='biped maintainers',
    maintainer_email='biped@example.org',
    description='ROS 2 nodes of the passive-foot biped',
    license='Apache-2.0',
    entry_points={'console_scripts': [
        'sim_bridge = biped_ros.sim_bridge:main',
        'state_estimator = biped_ros.state_estimator:main',
        'wbos_controller = biped_ros.wbos_controller:main',
        'foot_placement_planner = biped_ros.foot_placement_planner:main',
        'recorder = biped_ros.recorder:main',
        'robot_tf = biped_ros.robot_tf:main',
        'container = biped_ros.container:main',
        'driver_template = biped_ros.driver_template:main',
        'ros2_control_adapter = biped_ros.ros2_control_adapter:main',
    ]},
)
