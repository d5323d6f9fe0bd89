add_library(cdnc_io src/json.cpp src/config_json.cpp src/event_json.cpp src/integer.cpp
  src/results_json.cpp src/text.cpp src/study_json.cpp src/optimizers_json.cpp)
add_library(cdnc::io ALIAS cdnc_io)
target_include_directories(cdnc_io PUBLIC include)
target_link_libraries(cdnc_io PUBLIC cdnc::core nlohmann_json::nlohmann_json PRIVATE cdnc_warnings)
