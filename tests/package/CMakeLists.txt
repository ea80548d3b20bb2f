# A consumer of the installed genusmap package; built and run by tests/package/run.sh.
cmake_minimum_required(VERSION 3.25)
project(genusmap_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(genusmap REQUIRED)
add_executable(genusmap_consumer main.cpp)
target_link_libraries(genusmap_consumer PRIVATE genusmap::engine genusmap::io)
