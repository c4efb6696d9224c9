# armorflow::cfd — the CFD engine (volume-averaged NS on a MAC grid); no transport headers.
add_library(armorflow_cfd
  src/CfdConfig.cpp
  src/ConvectionScheme.cpp
  src/FlowSolver.cpp
  src/MultigridPoisson.cpp
  src/PoissonSystem.cpp
  src/PressureSolver.cpp
  src/TurbulenceModel.cpp)
add_library(armorflow::cfd ALIAS armorflow_cfd)
target_include_directories(armorflow_cfd PUBLIC include)
target_link_libraries(armorflow_cfd
  PUBLIC armorflow::common Eigen3::Eigen
  PRIVATE OpenMP::OpenMP_CXX armorflow::warnings)
