# A project outside the toolkit that uses it the way users will.
cmake_minimum_required(VERSION 3.22)
project(ilc_consumer LANGUAGES CXX)
find_package(ilc 0.1 REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE ilc::design)
