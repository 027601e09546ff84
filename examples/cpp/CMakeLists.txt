# A project of its own that uses an installed ActiveAero:
#   cmake -S examples/cpp -B build-example -DCMAKE_PREFIX_PATH=/path/to/prefix
#   cmake --build build-example && ./build-example/duffing_servo
cmake_minimum_required(VERSION 3.25)
project(DuffingServo LANGUAGES CXX)

find_package(ActiveAero 0.1 REQUIRED)

add_executable(duffing_servo duffing_servo.cpp)
target_compile_features(duffing_servo PRIVATE cxx_std_20)
target_link_libraries(duffing_servo PRIVATE ActiveAero::solvers)
