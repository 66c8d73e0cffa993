cmake_minimum_required(VERSION 3.8)
project(smi_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)

# The same definitions smi_console/data/bag_layout.py registers into rosbags (a test
# checks that they agree), so bags written without ROS decode here.
rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/SkinFrame.msg"
  "msg/SkinLabel.msg"
  DEPENDENCIES std_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
