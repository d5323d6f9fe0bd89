find_package(Python3 COMPONENTS Interpreter REQUIRED)
add_test(NAME golden.simulate
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_simulate.py $<TARGET_FILE:cdnc>)
# baseline controllers and the scorecard (spec/BASELINES.md)
add_test(NAME golden.baselines
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_baselines.py $<TARGET_FILE:cdnc>)
set_tests_properties(golden.simulate golden.baselines PROPERTIES LABELS golden TIMEOUT 120)
