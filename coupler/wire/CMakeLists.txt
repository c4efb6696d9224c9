# armorflow::wire: ZeroMQ transport, message translation (protobuf <-> plain structs), the
# service-side protocol state machine and the coupler-side supervised peer link.
add_library(armorflow_wire
  src/Codec.cpp
  src/Channel.cpp
  src/MessageLimit.cpp
  src/ServiceLoop.cpp
  src/PeerLink.cpp
  src/ServiceMain.cpp
  src/Curve.cpp
  src/AccessLog.cpp
  src/ZapHandler.cpp
  src/ConnectionMonitor.cpp)
add_library(armorflow::wire ALIAS armorflow_wire)
target_include_directories(armorflow_wire PUBLIC include)
target_link_libraries(armorflow_wire
  PUBLIC armorflow::common cppzmq Threads::Threads
  PRIVATE CLI11::CLI11
  PRIVATE armorflow::proto armorflow::warnings)
# GCC 12 reports -Wnull-dereference inside the generated protobuf accessors once they are inlined
# here (the generated header is a SYSTEM include, but middle-end warnings ignore that).
set_source_files_properties(src/Codec.cpp PROPERTIES COMPILE_OPTIONS "-Wno-null-dereference")
