ft_add_library(fusion DEPS fingertrack::hand fingertrack::io fingertrack::blas_first Ceres::ceres)
