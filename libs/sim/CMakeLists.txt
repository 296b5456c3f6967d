ft_add_library(sim DEPS fingertrack::hand fingertrack::io PRIVATE_DEPS tomlplusplus::tomlplusplus)
# Ceres headers only (ceres/tiny_solver.h and Jet, the retargeting's chain solve): linking
# libceres would put ATLAS into every binary that links sim (TOOLCHAIN.md, BLAS).
target_include_directories(ft_sim PRIVATE $<TARGET_PROPERTY:Ceres::ceres,INTERFACE_INCLUDE_DIRECTORIES>)
