# Built by tests/CMakeLists.txt as an external project with clang, whose
# libFuzzer the default compiler may lack: the harness and the engine's
# YAML reader (document.cpp), instrumented for coverage, with the address
# and undefined-behaviour sanitizers.
cmake_minimum_required(VERSION 3.25)
project(arcmas_libfuzzer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT ARCMAS_SOURCE_DIR)
  message(FATAL_ERROR "ARCMAS_SOURCE_DIR must name the arcmas source tree")
endif()
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(fmt REQUIRED)
add_executable(fuzz_yaml fuzz_yaml.cpp "${ARCMAS_SOURCE_DIR}/engine/src/config/document.cpp")
target_include_directories(fuzz_yaml PRIVATE "${ARCMAS_SOURCE_DIR}/engine/src" "${ARCMAS_SOURCE_DIR}/engine/include")
target_link_libraries(fuzz_yaml PRIVATE yaml-cpp nlohmann_json::nlohmann_json fmt::fmt)
target_compile_options(fuzz_yaml PRIVATE -O1 -g -fno-omit-frame-pointer -fsanitize=fuzzer,address,undefined
                                         -fno-sanitize-recover=undefined)
target_link_options(fuzz_yaml PRIVATE -fsanitize=fuzzer,address,undefined)
