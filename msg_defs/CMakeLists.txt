cmake_minimum_required(VERSION 3.8)
project(mctraj_msgs)

if(CMAKE_COMPILER_IS_GNUCXX OR CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  add_compile_options(-Wall -Wextra -Wpedantic)
endif()

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(action_msgs REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(geometry_msgs REQUIRED)
find_package(sensor_msgs REQUIRED)
find_package(std_msgs REQUIRED)
find_package(trajectory_msgs REQUIRED)

# The action's goal and result are the service's request and response: they are
# copied from srv/PlanTrajectory.srv into action/PlanTrajectory.action.in, so
# each field is written once (rosidl has no include).
file(READ "${CMAKE_CURRENT_SOURCE_DIR}/srv/PlanTrajectory.srv" _plan_srv)
string(FIND "${_plan_srv}" "\n---\n" _plan_split)
if(_plan_split LESS 0)
  message(FATAL_ERROR "srv/PlanTrajectory.srv has no '---' line")
endif()
string(SUBSTRING "${_plan_srv}" 0 ${_plan_split} PLAN_TRAJECTORY_GOAL)
math(EXPR _plan_result_start "${_plan_split} + 5")
string(SUBSTRING "${_plan_srv}" ${_plan_result_start} -1 PLAN_TRAJECTORY_RESULT)
string(STRIP "${PLAN_TRAJECTORY_RESULT}" PLAN_TRAJECTORY_RESULT)
configure_file(action/PlanTrajectory.action.in
  "${CMAKE_CURRENT_BINARY_DIR}/generated/action/PlanTrajectory.action" @ONLY)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/LinkTrajectory.msg"
  "msg/PlanRequest.msg"
  "msg/PlannerStatus.msg"
  "msg/SolveSummary.msg"
  "msg/SolverIteration.msg"
  "srv/PlanTrajectory.srv"
  "${CMAKE_CURRENT_BINARY_DIR}/generated:action/PlanTrajectory.action"
  DEPENDENCIES action_msgs builtin_interfaces geometry_msgs sensor_msgs std_msgs
  trajectory_msgs
)

# The pip-installed ROS 2 wheels export CMake targets whose
# INTERFACE_INCLUDE_DIRECTORIES name paths of the machine they were built on
# (e.g. /opt/python/cp311-cp311/include/python3.11 and a numpy include below
# it). CMake refuses to generate with a non-existent include directory, so
# drop such entries from every imported target of this directory. On a normal
# ROS 2 install every directory exists and this loop changes nothing.
get_property(_mctraj_imported DIRECTORY PROPERTY IMPORTED_TARGETS)
foreach(_target IN LISTS _mctraj_imported)
  get_target_property(_dirs ${_target} INTERFACE_INCLUDE_DIRECTORIES)
  if(NOT _dirs)
    continue()
  endif()
  set(_kept "")
  set(_dropped FALSE)
  foreach(_dir IN LISTS _dirs)
    # Keep generator expressions and every directory that exists.
    if(_dir MATCHES "^\\$<" OR EXISTS "${_dir}")
      list(APPEND _kept "${_dir}")
    else()
      set(_dropped TRUE)
      message(STATUS "mctraj_msgs: ${_target}: dropping missing include dir ${_dir}")
    endif()
  endforeach()
  if(_dropped)
    set_target_properties(${_target} PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_kept}")
  endif()
endforeach()

ament_export_dependencies(rosidl_default_runtime)

ament_package()
