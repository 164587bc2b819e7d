# bootstrap cli: see agent/CMakeLists.txt
