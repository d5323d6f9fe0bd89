find_package(Python3 COMPONENTS Interpreter REQUIRED)
# /usr/bin/python3: the waypoint cases take their reference from waypoints_model.py (SciPy)
add_test(NAME golden.simulate
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_simulate.py $<TARGET_FILE:cdnc>)
# baseline controllers and the scorecard (spec/BASELINES.md)
add_test(NAME golden.baselines
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_baselines.py $<TARGET_FILE:cdnc>)
set_tests_properties(golden.simulate golden.baselines PROPERTIES LABELS golden TIMEOUT 120)

# the waypoint reference of spec/PATHS.md against waypoints_model.py (SciPy's splines)
add_executable(cdnc_waypoint_reference waypoint_reference.cpp)
target_link_libraries(cdnc_waypoint_reference PRIVATE cdnc::core nlohmann_json::nlohmann_json cdnc_warnings)
add_test(NAME golden.waypoints
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_waypoints.py $<TARGET_FILE:cdnc_waypoint_reference>)
set_tests_properties(golden.waypoints PROPERTIES LABELS golden TIMEOUT 120)

# controller.kind mpc: plans recomputed from spec/BASELINES.md, and SciPy's L-BFGS-B started at them
add_test(NAME golden.mpc
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_mpc.py $<TARGET_FILE:cdnc>)
set_tests_properties(golden.mpc PROPERTIES LABELS golden TIMEOUT 120)

# the real plant of spec/PLANT.md (engine model) against plant_model.py
add_test(NAME golden.plant
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_plant.py $<TARGET_FILE:cdnc>)
set_tests_properties(golden.plant PROPERTIES LABELS golden TIMEOUT 120)
