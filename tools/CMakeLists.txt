add_executable(arcmas arcmas/main.cpp)
target_link_libraries(arcmas PRIVATE arcmas_engine CLI11::CLI11 fmt::fmt)
set_target_properties(arcmas PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/bin")
install(TARGETS arcmas RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
