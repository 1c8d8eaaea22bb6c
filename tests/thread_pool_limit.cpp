// A thread that cannot start is an error, not a deadlock (highway/thread_pool.hpp). In a child
// process limited to one thread (RLIMIT_NPROC; root ignores it, so the child drops to nobody
// first), ThreadPool(4) must throw naming simulation.threads and return; SIGALRM ends a
// deadlock. Exit 0: checked and right; 1: wrong; 77 (ctest: skipped): the limit did not apply
// here (a container or kernel where RLIMIT_NPROC has no effect), so nothing could be checked.
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <lfmcts/highway/thread_pool.hpp>
#include <stdexcept>
#include <string>

int main() {
  const pid_t pid = fork();
  if (pid < 0) {
    std::perror("fork");
    return 1;
  }
  if (pid == 0) {
    alarm(20);
    if (geteuid() == 0 && (setgid(65534) != 0 || setuid(65534) != 0)) _exit(3);
    const rlimit one{1, 1};
    if (setrlimit(RLIMIT_NPROC, &one) != 0) _exit(4);
    try {
      lfmcts::highway::ThreadPool pool(4);
      _exit(5);  // every thread started: the limit did not apply
    } catch (const std::runtime_error& e) {
      _exit(std::string(e.what()).find("simulation.threads") != std::string::npos ? 0 : 6);
    }
  }
  int status = 0;
  if (waitpid(pid, &status, 0) != pid) {
    std::perror("waitpid");
    return 1;
  }
  if (!WIFEXITED(status)) {
    std::fprintf(stderr, "the child did not exit (status %d): a deadlock ended by SIGALRM?\n",
                 status);
    return 1;
  }
  const int code = WEXITSTATUS(status);
  if (code == 5) {
    std::printf("skipped: RLIMIT_NPROC did not limit threads here\n");
    return 77;
  }
  if (code != 0) {
    std::fprintf(stderr,
                 "child exit %d (3, 4: could not set up the limit; 6: the error does not "
                 "name simulation.threads)\n",
                 code);
    return 1;
  }
  std::printf("ThreadPool(4) under a one-thread limit threw, naming simulation.threads\n");
  return 0;
}
