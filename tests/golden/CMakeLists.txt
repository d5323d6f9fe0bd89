find_package(Python3 COMPONENTS Interpreter REQUIRED)
add_test(NAME golden.simulate
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_simulate.py $<TARGET_FILE:cdnc>)
