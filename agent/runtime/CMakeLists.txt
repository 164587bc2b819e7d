# bootstrap runtime: see agent/CMakeLists.txt
