add_executable(cdnc main.cpp)
target_link_libraries(cdnc PRIVATE cdnc::io cdnc_warnings)
install(TARGETS cdnc RUNTIME DESTINATION bin)
target_compile_definitions(cdnc PRIVATE CDNC_VERSION="${PROJECT_VERSION}")
