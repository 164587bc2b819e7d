# bootstrap learning: see agent/CMakeLists.txt
