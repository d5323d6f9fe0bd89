add_library(cdnc_core
  src/config.cpp
  src/reference.cpp
  src/reference_steps.cpp
  src/waypoints.cpp
  src/feasibility.cpp
  src/robot.cpp
  src/prediction.cpp
  src/horizon_batch.cpp
  src/controller_kind.cpp
  src/controller.cpp
  src/cdnc_network.cpp
  src/kanayama.cpp
  src/ramsete.cpp
  src/scorecard.cpp
  src/simulation.cpp
  src/sample_search.cpp
  src/swarm.cpp
  src/task_pool.cpp
  src/tuning.cpp
  src/study.cpp
  src/mpc.cpp
)
add_library(cdnc::core ALIAS cdnc_core)
target_include_directories(cdnc_core PUBLIC include PRIVATE src)
target_compile_features(cdnc_core PUBLIC cxx_std_20)
target_link_libraries(cdnc_core PRIVATE cdnc_warnings PUBLIC Threads::Threads Eigen3::Eigen)
# Same numbers on every SIMD path and thread count: no fused multiply-add where one path would
# contract and another not (the batch kernels do each lane's arithmetic in the scalar order).
target_compile_options(cdnc_core PRIVATE -ffp-contract=off)
# The lane types cross no ABI boundary (the kernels are inlined whole), so GCC's note that
# passing them changes with AVX does not apply.
target_compile_options(cdnc_core PRIVATE -Wno-psabi)
