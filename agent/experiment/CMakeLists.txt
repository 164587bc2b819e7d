# bootstrap experiment: see agent/CMakeLists.txt
