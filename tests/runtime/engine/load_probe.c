/* What loading the runtime costs an application, measured the way a plugin host loads it:
 * dlopen the library, create a tracker from a model file, destroy it, dlclose.
 *   ft_load_probe LIBFINGERTRACK.so MODEL.pt [FORBIDDEN ...]
 * Prints the wall time, the CPU time and the resident memory added by dlopen and by
 * ft_tracker_create, the
 * shared libraries the process maps, and whether dlclose unloaded the library. Exit status 1
 * when a mapped library's path contains one of the FORBIDDEN words (e.g. torch c10 hdf5),
 * or when the library stays mapped after dlclose.
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

typedef int (*create_fn)(const char*, const void*, void**);
typedef void (*destroy_fn)(void*);
typedef const char* (*error_fn)(const void*);

static double clock_ms(clockid_t id) {
  struct timespec ts;
  clock_gettime(id, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec / 1e6;
}
static double now_ms(void) { return clock_ms(CLOCK_MONOTONIC); }
/* CPU time of the process: what the calls cost when other processes share the cores. */
static double cpu_ms(void) { return clock_ms(CLOCK_PROCESS_CPUTIME_ID); }

static double rss_mb(void) {
  long pages = 0, resident = 0;
  FILE* f = fopen("/proc/self/statm", "r");
  if (!f) return 0;
  if (fscanf(f, "%ld %ld", &pages, &resident) != 2) resident = 0;
  fclose(f);
  return (double)resident * (double)sysconf(_SC_PAGESIZE) / (1024.0 * 1024.0);
}

/* Distinct mapped .so files; the number whose path contains `needle` (NULL: all). */
static int mapped(const char* needle, int print) {
  char line[4096], last[4096] = "";
  int n = 0;
  FILE* f = fopen("/proc/self/maps", "r");
  if (!f) return -1;
  while (fgets(line, sizeof line, f)) {
    char* path = strchr(line, '/');
    if (!path || !strstr(path, ".so")) continue;
    path[strcspn(path, "\n")] = '\0';
    if (strcmp(path, last) == 0) continue;
    strncpy(last, path, sizeof last - 1);
    if (needle && !strstr(path, needle)) continue;
    ++n;
    if (print) printf("  mapped: %s\n", path);
  }
  fclose(f);
  return n;
}

int main(int argc, char** argv) {
  double t0, t1, t2, c0, c1, c2, r0, r1, r2;
  void *lib, *tracker = NULL;
  create_fn create;
  int i, bad = 0, libs_before, libs_after, status;
  if (argc < 3) {
    fprintf(stderr, "usage: %s LIBFINGERTRACK.so MODEL.pt [FORBIDDEN ...]\n", argv[0]);
    return 2;
  }
  libs_before = mapped(NULL, 0);
  r0 = rss_mb();
  c0 = cpu_ms();
  t0 = now_ms();
  lib = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
  t1 = now_ms();
  c1 = cpu_ms();
  r1 = rss_mb();
  if (!lib) {
    fprintf(stderr, "dlopen: %s\n", dlerror());
    return 1;
  }
  create = (create_fn)dlsym(lib, "ft_tracker_create");
  if (!create) {
    fprintf(stderr, "dlsym: %s\n", dlerror());
    return 1;
  }
  status = create(argv[2], NULL, &tracker);
  t2 = now_ms();
  c2 = cpu_ms();
  r2 = rss_mb();
  if (status != 0) {
    fprintf(stderr, "ft_tracker_create: %s\n", ((error_fn)dlsym(lib, "ft_last_error_message"))(NULL));
    return 1;
  }
  libs_after = mapped(NULL, 0);
  printf("dlopen %.1f ms (+%.1f MB resident), ft_tracker_create %.1f ms (+%.1f MB), total %.1f ms "
         "+%.1f MB; CPU time dlopen %.1f ms, create %.1f ms; %d shared libraries mapped (%d before "
         "dlopen)\n",
         t1 - t0, r1 - r0, t2 - t1, r2 - r1, t2 - t0, r2 - r0, c1 - c0, c2 - c1, libs_after, libs_before);
  for (i = 3; i < argc; ++i)
    if (mapped(argv[i], 1) > 0) {
      printf("forbidden library mapped: *%s*\n", argv[i]);
      bad = 1;
    }
  ((destroy_fn)dlsym(lib, "ft_tracker_destroy"))(tracker);
  dlclose(lib);
  {
    const char* base = strrchr(argv[1], '/');
    const int still = mapped(base ? base + 1 : argv[1], 0);
    printf("after dlclose: %s\n", still ? "still mapped (not unloadable)" : "unloaded");
    if (still) bad = 1;
  }
  return bad;
}
