/* Runs a libFuzzer harness over files, without libFuzzer: the regression
 * tests of the normal suite (every crash input the fuzzers found, and a
 * sample of the seeds) go through the same code as the fuzzing.
 *   fuzz_X_run FILE|DIR...   (each file is one input; a directory, each
 *   file in it).  Exit 0 when every input passed its invariants (a broken
 *   one aborts). */
#include <dirent.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "fuzz.h"

static int run_file(const char *path)
{
    FILE *fp = fopen(path, "rb");
    unsigned char *buf = NULL;
    size_t cap = 0, len = 0, got;
    if (!fp) {
        fprintf(stderr, "%s: cannot open\n", path);
        return 1;
    }
    do {
        if (len == cap) {
            unsigned char *nb = realloc(buf, cap ? 2 * cap : 65536);
            if (!nb) {
                fclose(fp);
                free(buf);
                return 1;
            }
            buf = nb;
            cap = cap ? 2 * cap : 65536;
        }
        got = fread(buf + len, 1, cap - len, fp);
        len += got;
    } while (got > 0);
    fclose(fp);
    LLVMFuzzerTestOneInput(buf, len);
    free(buf);
    return 0;
}

int main(int argc, char **argv)
{
    int i, bad = 0, count = 0;
    for (i = 1; i < argc; i++) {
        struct stat st;
        if (stat(argv[i], &st) == 0 && S_ISDIR(st.st_mode)) {
            DIR *d = opendir(argv[i]);
            struct dirent *e;
            char path[4096];
            while (d && (e = readdir(d)) != NULL) {
                if (e->d_name[0] == '.')
                    continue;
                snprintf(path, sizeof path, "%s/%s", argv[i], e->d_name);
                bad |= run_file(path);
                count++;
            }
            if (d)
                closedir(d);
        } else {
            bad |= run_file(argv[i]);
            count++;
        }
    }
    printf("%d inputs run\n", count);
    return bad;
}
