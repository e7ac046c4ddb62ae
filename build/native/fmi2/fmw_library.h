/* Loading an FMU's shared library on Linux (dlopen) and Windows (LoadLibrary): what the project's C hosts
   share (the test hosts through fmw_test_host.h, the co-simulation master build/native/cosim/). Header-only
   (static inline: a host that uses only some of these gets no unused-function warning). */
#ifndef FMW_LIBRARY_H
#define FMW_LIBRARY_H

#include <stdio.h>
#include <string.h>

#ifdef _WIN32
#include <windows.h>
/* An absolute path is loaded with the DLL's own folder first in the search for the libraries it needs
   (what FMPy gets by changing into that folder); a relative one as LoadLibrary finds it. */
static inline void *open_library(const char *path) {
    int absolute = (path[0] && path[1] == ':') || path[0] == '\\' || path[0] == '/';
    return absolute ? (void *)LoadLibraryExA(path, NULL, LOAD_WITH_ALTERED_SEARCH_PATH) : (void *)LoadLibraryA(path);
}
static inline void *symbol(void *lib, const char *name) {
    FARPROC p = GetProcAddress((HMODULE)lib, name);
    void *out;
    memcpy(&out, &p, sizeof out);
    return out;
}
static inline void close_library(void *lib) { FreeLibrary((HMODULE)lib); }
/* Why the last open_library failed, in `out` (`size` bytes). */
static inline const char *library_error(char *out, size_t size) {
    snprintf(out, size, "Windows error %lu", (unsigned long)GetLastError());
    return out;
}
#else
#include <dlfcn.h>
static inline void *open_library(const char *path) { return dlopen(path, RTLD_NOW | RTLD_LOCAL); }
static inline void *symbol(void *lib, const char *name) { return dlsym(lib, name); }
static inline void close_library(void *lib) { dlclose(lib); }
static inline const char *library_error(char *out, size_t size) {
    const char *why = dlerror();
    snprintf(out, size, "%s", why ? why : "unknown dlopen error");
    return out;
}
#endif

#endif
