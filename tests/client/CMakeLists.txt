# The Python client (clients/python), installed by pip into a fresh venv as a student would, then
# run against the real server: every method and error (check_api.py) and the examples
# (check_examples.py). /usr/bin/python3 with Debian's python3-venv, -pip and -setuptools.
set(CDNC_SYSTEM_PYTHON /usr/bin/python3 CACHE FILEPATH "Python with python3-jsonschema and python3-prometheus-client")
foreach(check api examples)
  add_test(NAME client.${check}
    COMMAND ${CDNC_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/in_venv.py ${PROJECT_SOURCE_DIR}/clients/python
            ${CMAKE_CURRENT_SOURCE_DIR}/check_${check}.py
            $<TARGET_FILE:cdnc-server> $<TARGET_FILE:cdnc> ${PROJECT_SOURCE_DIR}/web)
  set_tests_properties(client.${check} PROPERTIES LABELS client TIMEOUT 600)
endforeach()

# The client's annotations, checked as a user's type checker would (Debian's mypy, --strict): a
# public method without types, or a type that lies, fails the suite.
find_program(CDNC_MYPY mypy)
if(CDNC_MYPY)
  add_test(NAME client.types
    COMMAND ${CDNC_MYPY} --strict --cache-dir ${CMAKE_CURRENT_BINARY_DIR}/mypy-cache
            ${PROJECT_SOURCE_DIR}/clients/python/src/cdnc_client)
else()
  # Not skipped: a machine without mypy fails this test and says how to get it.
  add_test(NAME client.types COMMAND sh -c "echo 'mypy not found: scripts/install-deps.sh test'; exit 1")
endif()
set_tests_properties(client.types PROPERTIES LABELS client TIMEOUT 300)
