find_package(Python3 COMPONENTS Interpreter REQUIRED)
add_test(NAME cli.end_to_end
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_cli.py $<TARGET_FILE:cdnc>)
add_test(NAME cli.study
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_study.py $<TARGET_FILE:cdnc>)
add_test(NAME cli.tuned_numbers
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_tuned_numbers.py $<TARGET_FILE:cdnc>)
add_test(NAME cli.output
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_output.py $<TARGET_FILE:cdnc>)
add_test(NAME cli.path
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_path.py $<TARGET_FILE:cdnc>)
add_test(NAME cli.optimizers
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_optimizers.py $<TARGET_FILE:cdnc>)
