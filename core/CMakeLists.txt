add_library(cdnc_core
  src/config.cpp
  src/reference/reference.cpp
  src/reference/reference_steps.cpp
  src/reference/waypoints.cpp
  src/reference/feasibility.cpp
  src/plant/robot.cpp
  src/plant/prediction.cpp
  src/kernels/horizon_batch.cpp
  src/controllers/controller_kind.cpp
  src/controllers/controller.cpp
  src/controllers/cdnc_network.cpp
  src/controllers/kanayama.cpp
  src/controllers/ramsete.cpp
  src/controllers/scorecard.cpp
  src/plant/simulation.cpp
  src/plant/mujoco_engine.cpp
  src/plant/real_plant.cpp
  src/tuning/optimizer_study.cpp
  src/tuning/pagmo_search.cpp
  src/tuning/sample_search.cpp
  src/tuning/swarm.cpp
  src/tuning/task_pool.cpp
  src/tuning/tuning.cpp
  src/tuning/pagmo_tuning.cpp
  src/study/study.cpp
  src/controllers/mpc.cpp
)
add_library(cdnc::core ALIAS cdnc_core)
target_include_directories(cdnc_core PUBLIC include PRIVATE src)
target_compile_features(cdnc_core PUBLIC cxx_std_20)
target_link_libraries(cdnc_core PRIVATE cdnc_warnings mujoco::mujoco Pagmo::pagmo PUBLIC Threads::Threads Eigen3::Eigen)

# Engine mujoco's model (models/differential_drive.xml) is compiled into the library: the core
# reads no files at run time. Editing the XML re-runs CMake, which regenerates the header.
set(_cdnc_mjcf ${CMAKE_CURRENT_SOURCE_DIR}/models/differential_drive.xml)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${_cdnc_mjcf})
file(READ ${_cdnc_mjcf} CDNC_DIFFERENTIAL_DRIVE_MJCF)
configure_file(src/plant/differential_drive_mjcf.hpp.in
               ${CMAKE_CURRENT_BINARY_DIR}/generated/plant/differential_drive_mjcf.hpp @ONLY)
target_include_directories(cdnc_core PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
# Same numbers on every SIMD path and thread count: no fused multiply-add where one path would
# contract and another not (the batch kernels do each lane's arithmetic in the scalar order).
target_compile_options(cdnc_core PRIVATE -ffp-contract=off)
# The lane types cross no ABI boundary (the kernels are inlined whole), so GCC's note that
# passing them changes with AVX does not apply.
target_compile_options(cdnc_core PRIVATE -Wno-psabi)
