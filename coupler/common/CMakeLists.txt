add_library(armorflow_common
  src/Log.cpp
  src/Config.cpp
  src/Endpoint.cpp
  src/CurveKeyFile.cpp
  src/Memory.cpp
  src/FileBytes.cpp)
add_library(armorflow::common ALIAS armorflow_common)
target_include_directories(armorflow_common PUBLIC include)
target_link_libraries(armorflow_common PUBLIC Eigen3::Eigen yaml-cpp PRIVATE armorflow::warnings)
