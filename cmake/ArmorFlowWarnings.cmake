# Warning flags as an INTERFACE target; -Werror is switched on by ARMORFLOW_WERROR (CI sets it).
add_library(armorflow_warnings INTERFACE)
add_library(armorflow::warnings ALIAS armorflow_warnings)
target_compile_options(armorflow_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Wold-style-cast -Wcast-align
  -Woverloaded-virtual -Wconversion -Wno-sign-conversion -Wnull-dereference -Wdouble-promotion
  -Wformat=2 -Wimplicit-fallthrough)
if(ARMORFLOW_WERROR)
  target_compile_options(armorflow_warnings INTERFACE -Werror)
endif()
