# API description and metrics, checked against the real server with Debian's Python packages
# (python3-jsonschema, python3-prometheus-client): /usr/bin/python3, whatever python3 is on PATH.
set(CDNC_SYSTEM_PYTHON /usr/bin/python3 CACHE FILEPATH "Python with python3-jsonschema and python3-prometheus-client")
foreach(check openapi metrics access limits optimizers)
  add_test(NAME api:${check}
    COMMAND ${CDNC_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_${check}.py
            $<TARGET_FILE:cdnc-server> ${PROJECT_SOURCE_DIR}/web)
  set_tests_properties(api:${check} PROPERTIES LABELS "endpoint;api" TIMEOUT 120)
endforeach()
