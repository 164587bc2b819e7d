# bootstrap perception: see agent/CMakeLists.txt
