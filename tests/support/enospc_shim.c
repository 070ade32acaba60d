/* A disk of ARCMAS_ENOSPC_BYTES bytes for hosts where a small tmpfs cannot
 * be mounted: write(2) to regular files counts against it, the write that
 * crosses the limit is cut short and every later one fails with ENOSPC,
 * as a full file system does. pwrite(2) is left alone: it stands for
 * rewriting blocks the file already owns. Loaded with LD_PRELOAD. */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <errno.h>
#include <stdlib.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <unistd.h>

static long long used;

ssize_t write(int fd, const void* buf, size_t n) {
  static ssize_t (*real)(int, const void*, size_t);
  if (!real) real = (ssize_t(*)(int, const void*, size_t))dlsym(RTLD_NEXT, "write");
  struct stat st;
  const char* limit_text = getenv("ARCMAS_ENOSPC_BYTES");
  if (!limit_text || fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) return real(fd, buf, n);
  const long long limit = atoll(limit_text);
  long long room = limit - __atomic_load_n(&used, __ATOMIC_SEQ_CST);
  if (room <= 0) {
    errno = ENOSPC;
    return -1;
  }
  if ((long long)n > room) n = (size_t)room;
  const ssize_t w = real(fd, buf, n);
  if (w > 0) __atomic_add_fetch(&used, (long long)w, __ATOMIC_SEQ_CST);
  return w;
}
