find_package(doctest REQUIRED)
include(doctest)

add_executable(cdnc_unit_tests
  main.cpp
  test_config.cpp
  test_reference.cpp
  test_waypoints.cpp
  test_feasibility.cpp
  test_robot.cpp
  test_mujoco_engine.cpp
  test_controller_kind.cpp
  test_controller.cpp
  test_cdnc_network.cpp
  test_kanayama.cpp
  test_ramsete.cpp
  test_scorecard.cpp
  test_allocation.cpp
  test_simulation.cpp
  test_swarm.cpp
  test_task_pool.cpp
  test_tuning.cpp
  test_optimizers.cpp
  test_simd.cpp
  test_json.cpp
  test_study.cpp
  test_study_json.cpp
  test_integer.cpp
  test_text.cpp
  test_mpc.cpp
  test_mpc_kind.cpp
  test_real_plant.cpp
)
target_link_libraries(cdnc_unit_tests PRIVATE cdnc::io doctest::doctest cdnc_warnings)
# test_simd.cpp tests the batch kernels' internals.
target_include_directories(cdnc_unit_tests PRIVATE ${PROJECT_SOURCE_DIR}/core/src)
target_compile_options(cdnc_unit_tests PRIVATE -Wno-psabi)
doctest_discover_tests(cdnc_unit_tests TEST_PREFIX "unit." PROPERTIES LABELS unit)

# The server's parts in-process (EventLog, StreamLoop, JobTable, BatchedWriter, AccessControl):
# private to cdnc_server, so the tests include its src/ and link the library; they build with
# the server only.
if(TARGET cdnc_server)
  add_executable(cdnc_server_unit_tests
    main.cpp
    server/test_access.cpp
    server/test_batched_writer.cpp
    server/test_event_log.cpp
    server/test_job_table.cpp
  )
  target_link_libraries(cdnc_server_unit_tests PRIVATE cdnc_server doctest::doctest cdnc_warnings)
  target_include_directories(cdnc_server_unit_tests PRIVATE ${PROJECT_SOURCE_DIR}/server/src)
  doctest_discover_tests(cdnc_server_unit_tests TEST_PREFIX "unit.server." PROPERTIES LABELS unit)
endif()
