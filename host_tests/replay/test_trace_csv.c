/* SPDX-License-Identifier: Apache-2.0 */
/*
 * test_trace_csv.c — unit tests of the host trace reader (trace_csv.h) and
 * the binary trace files (trace_bin.h).
 *
 *   test_trace_csv CASE TMPDIR     runs one case, exit 0 = pass
 *
 * Cases are registered one ctest test each (label unit).
 */
#define _POSIX_C_SOURCE 200809L

#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <zlib.h>

#include "../common/tcase.h"
#include "trace_bin.h"
#include "trace_csv.h"

static const char *g_dir = ".";
static trace_csv_t g_r;

static const char *tmp_path(const char *name)
{
    static char buf[8][512];
    static int k = 0;
    k = (k + 1) % 8;
    snprintf(buf[k], sizeof buf[k], "%s/%s", g_dir, name);
    return buf[k];
}

static const char *write_file(const char *name, const char *text)
{
    const char *p = tmp_path(name);
    FILE *f = fopen(p, "wb");
    if (f == NULL) {
        perror(p);
        exit(1);
    }
    fputs(text, f);
    fclose(f);
    return p;
}

/* Opens TEXT as a file and reads all rows; returns the final status
 * (TRACE_CSV_EOF or TRACE_CSV_ERR). Error text left in g_r. */
static int read_all(const char *name, const char *text, unsigned long *rows)
{
    const char *p = write_file(name, text);
    *rows = 0;
    if (trace_csv_open(&g_r, p) != 0) {
        trace_csv_close(&g_r);
        return TRACE_CSV_ERR;
    }
    int rc;
    while ((rc = trace_csv_next(&g_r)) == TRACE_CSV_ROW) {
        (*rows)++;
    }
    trace_csv_close(&g_r);
    return rc;
}

static int contains(const char *hay, const char *needle)
{
    if (strstr(hay, needle) == NULL) {
        fprintf(stderr, "  message \"%s\" lacks \"%s\"\n", hay, needle);
        return 0;
    }
    return 1;
}

static const char *k_good =
    "t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z,mag_x,mag_y,mag_z,gt_qw,moving\n"
    "0,0.003195698,0.003195698,0,0.08701729,0.1129342,9.850261,0.4058261,16.16334,-42.70474,nan,0\n"
    "0.0035,0.004260349,0.002131047,-0.005326745,0.08701729,0.1129342,9.783553,-0.03912836,16.46712,-42.10566,0.5,1\n"
    "0.007,1e-3,-2.5E+00,  3 ,nan,inf,-inf,nan,1,2,0.25,1\n";

static void case_parse(void)
{
    const char *p = write_file("good.csv", k_good);
    CHECK(trace_csv_open(&g_r, p) == 0);
    CHECK(trace_csv_has_mag(&g_r) == 1);
    int kq = trace_csv_want(&g_r, "gt_qw");
    int km = trace_csv_want(&g_r, "moving");
    CHECK(kq == 0 && km == 1);
    CHECK(trace_csv_want(&g_r, "gt_qx") == -1);
    CHECK(trace_csv_want(&g_r, "gt_qw") == kq);
    CHECK(trace_csv_next(&g_r) == TRACE_CSV_ROW);
    const hal_imu_sample_t *x = trace_csv_sample(&g_r);
    CHECK(x->t_us == 0);
    CHECK(x->gyr[0] == strtof("0.003195698", NULL));
    CHECK(x->gyr[2] == 0.0f);
    CHECK(x->acc[2] == strtof("9.850261", NULL));
    CHECK(x->mag[2] == strtof("-42.70474", NULL));
    CHECK(x->flags == HAL_IMU_MAG_VALID);
    CHECK(isnan(trace_csv_extra(&g_r, kq)));
    CHECK(trace_csv_extra(&g_r, km) == 0.0);
    CHECK(trace_csv_line(&g_r) == 2);
    CHECK(trace_csv_next(&g_r) == TRACE_CSV_ROW);
    CHECK(x->t_us == 3500);
    CHECK(trace_csv_extra(&g_r, kq) == 0.5);
    CHECK(trace_csv_extra(&g_r, km) == 1.0);
    CHECK(trace_csv_next(&g_r) == TRACE_CSV_ROW);
    /* NaN / inf in sensor columns are data, not errors */
    CHECK(x->t_us == 7000);
    CHECK(x->gyr[0] == 1e-3f && x->gyr[1] == -2.5f && x->gyr[2] == 3.0f);
    CHECK(isnan(x->acc[0]) && isinf(x->acc[1]) && x->acc[1] > 0 && isinf(x->acc[2]) && x->acc[2] < 0);
    CHECK(x->flags == 0); /* NaN mag => not valid */
    CHECK(trace_csv_next(&g_r) == TRACE_CSV_EOF);
    CHECK(trace_csv_close(&g_r) == 0);
}

/* Same data, columns permuted, CRLF line ends, no final newline: same samples. */
static void case_permuted(void)
{
    const char *a = write_file("a.csv", "t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z,mag_x,mag_y,mag_z\n"
                                        "1.5,0.1,0.2,0.3,1,2,9.8,10,20,-40\n"
                                        "1.5035,-0.1,-0.2,-0.3,-1,-2,-9.8,-10,-20,40\n");
    const char *b = write_file("b.csv", "mag_z,extra,acc_z,gyr_y,t_s,acc_x,mag_x,gyr_z,gyr_x,acc_y,mag_y\r\n"
                                        "-40,abc,9.8,0.2,1.5,1,10,0.3,0.1,2,20\r\n"
                                        "40,,-9.8,-0.2,1.5035,-1,-10,-0.3,-0.1,-2,-20");
    static trace_csv_t rb;
    CHECK(trace_csv_open(&g_r, a) == 0);
    CHECK(trace_csv_open(&rb, b) == 0);
    for (int i = 0; i < 2; i++) {
        CHECK(trace_csv_next(&g_r) == TRACE_CSV_ROW);
        CHECK(trace_csv_next(&rb) == TRACE_CSV_ROW);
        CHECK(memcmp(trace_csv_sample(&g_r), trace_csv_sample(&rb), sizeof(hal_imu_sample_t)) == 0);
    }
    CHECK(trace_csv_sample(&rb)->t_us == 1503500);
    CHECK(trace_csv_next(&g_r) == TRACE_CSV_EOF);
    CHECK(trace_csv_next(&rb) == TRACE_CSV_EOF);
    trace_csv_close(&g_r);
    trace_csv_close(&rb);
}

static void case_no_mag(void)
{
    unsigned long n;
    const char *p = write_file("nomag.csv", "acc_x,acc_y,acc_z,gyr_x,gyr_y,gyr_z,t_s\n0,0,9.8,0,0,0,0\n");
    CHECK(trace_csv_open(&g_r, p) == 0);
    CHECK(trace_csv_has_mag(&g_r) == 0);
    CHECK(trace_csv_next(&g_r) == TRACE_CSV_ROW);
    CHECK(trace_csv_sample(&g_r)->flags == 0);
    trace_csv_close(&g_r);
    CHECK(read_all("mag2.csv", "t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z,mag_x,mag_y\n0,0,0,0,0,0,9.8,1,2\n", &n) ==
          TRACE_CSV_ERR);
    CHECK(contains(trace_csv_error(&g_r), "mag2.csv:1: "));
    CHECK(contains(trace_csv_error(&g_r), "'mag_z'"));
}

static void case_missing_column(void)
{
    static const char *cols[] = {"t_s", "gyr_x", "gyr_y", "gyr_z", "acc_x", "acc_y", "acc_z"};
    for (int drop = 0; drop < 7; drop++) {
        char text[512] = "";
        char row[256] = "";
        for (int i = 0; i < 7; i++) {
            if (i == drop) {
                continue;
            }
            strcat(text, text[0] ? "," : "");
            strcat(text, cols[i]);
            strcat(row, row[0] ? ",1" : "1");
        }
        strcat(text, "\n");
        strcat(text, row);
        strcat(text, "\n");
        unsigned long n;
        CHECK(read_all("missing.csv", text, &n) == TRACE_CSV_ERR);
        char want[64];
        snprintf(want, sizeof want, "missing required column '%s'", cols[drop]);
        CHECK(contains(trace_csv_error(&g_r), want));
        CHECK(contains(trace_csv_error(&g_r), "missing.csv:1:"));
    }
    unsigned long n;
    CHECK(read_all("dup.csv", "t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z,gyr_y\n0,0,0,0,0,0,0,0\n", &n) == TRACE_CSV_ERR);
    CHECK(contains(trace_csv_error(&g_r), "duplicate column 'gyr_y'"));
}

static const char *k_hdr = "t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z\n";

static void expect_error(const char *body, const char *msg_part)
{
    char text[8192];
    snprintf(text, sizeof text, "%s%s", k_hdr, body);
    unsigned long n;
    CHECK(read_all("bad.csv", text, &n) == TRACE_CSV_ERR);
    CHECK(contains(trace_csv_error(&g_r), msg_part));
}

static void case_malformed(void)
{
    const char *ok = "0,0,0,0,0,0,9.8\n";
    char b[4096];
    snprintf(b, sizeof b, "%s%s0.007,0,0,0,0,abc,9.8\n", ok, ok);
    expect_error(b, "bad.csv:4: bad number 'abc' in column 'acc_y'");
    snprintf(b, sizeof b, "%s0.0035,0,0,0,0,0\n", ok);
    expect_error(b, "bad.csv:3: wrong field count: 6 fields, the header has 7");
    snprintf(b, sizeof b, "%s0.0035,0,0,0,0,0,9.8,1\n", ok);
    expect_error(b, "bad.csv:3: wrong field count: 8 fields");
    expect_error("0,0,,0,0,0,9.8\n", "bad.csv:2: empty value in column 'gyr_y'");
    expect_error("0,0,1.5x,0,0,0,9.8\n", "bad.csv:2: bad number '1.5x' in column 'gyr_y'");
    expect_error("0,0,1 2,0,0,0,9.8\n", "in column 'gyr_y'");
    expect_error("nan,0,0,0,0,0,9.8\n", "bad.csv:2: t_s = nan out of range");
    expect_error("-0.5,0,0,0,0,0,9.8\n", "t_s = -0.5 out of range");
    expect_error("1e10,0,0,0,0,0,9.8\n", "t_s = 1e10 out of range");
    expect_error("\n", "bad.csv:2: wrong field count: 1 fields");
    snprintf(b, sizeof b, "%s\n%s", ok, ok);
    expect_error(b, "bad.csv:3: wrong field count");
    /* over-long line */
    static char big[2 * TRACE_CSV_MAX_LINE];
    memset(big, '1', sizeof big - 2);
    big[sizeof big - 2] = '\n';
    big[sizeof big - 1] = '\0';
    big[0] = '0';
    big[1] = ',';
    expect_error(big, "bad.csv:2: line longer than");
    unsigned long n;
    CHECK(read_all("empty.csv", "", &n) == TRACE_CSV_ERR);
    CHECK(contains(trace_csv_error(&g_r), "empty.csv:1: empty file"));
    CHECK(read_all("hdr.csv", k_hdr, &n) == TRACE_CSV_ERR);
    CHECK(contains(trace_csv_error(&g_r), "hdr.csv:2: no data rows"));
    CHECK(read_all("hdr2.csv", "t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z", &n) == TRACE_CSV_ERR);
    CHECK(contains(trace_csv_error(&g_r), "no data rows"));
    /* rows before the bad one are delivered */
    snprintf(b, sizeof b, "%s%s%s0.01,0,0,x,0,0,9.8\n", ok, ok, ok);
    CHECK(read_all("bad3.csv", (snprintf(big, sizeof big, "%s%s", k_hdr, b), big), &n) == TRACE_CSV_ERR);
    CHECK(n == 3);
    CHECK(contains(trace_csv_error(&g_r), "bad3.csv:5: bad number 'x' in column 'gyr_z'"));
    CHECK(trace_csv_open(&g_r, tmp_path("does-not-exist.csv")) == TRACE_CSV_ERR);
    CHECK(contains(trace_csv_error(&g_r), "does-not-exist.csv: cannot open"));
    trace_csv_close(&g_r);
}

static void case_time(void)
{
    uint32_t us = 1;
    CHECK(trace_csv_seconds_to_us(0.0, &us) == 0 && us == 0);
    CHECK(trace_csv_seconds_to_us(0.0000004, &us) == 0 && us == 0);
    CHECK(trace_csv_seconds_to_us(0.0000006, &us) == 0 && us == 1);
    CHECK(trace_csv_seconds_to_us(0.0035, &us) == 0 && us == 3500);
    CHECK(trace_csv_seconds_to_us(186.3325, &us) == 0 && us == 186332500);
    CHECK(trace_csv_seconds_to_us(4294.967295, &us) == 0 && us == 4294967295u);
    CHECK(trace_csv_seconds_to_us(4294.9672965, &us) == 0 && us == 1); /* 2^32 + 1 us: the clock wraps */
    CHECK(trace_csv_seconds_to_us(-1e-9, &us) == -1);
    CHECK(trace_csv_seconds_to_us((double)NAN, &us) == -1);
    CHECK(trace_csv_seconds_to_us((double)INFINITY, &us) == -1);
    /* time going backwards is passed on in file order */
    const char *p = write_file("back.csv", "t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z\n"
                                           "1,0,0,0,0,0,9.8\n0.5,0,0,0,0,0,9.8\n2,0,0,0,0,0,9.8\n");
    CHECK(trace_csv_open(&g_r, p) == 0);
    uint32_t t[3] = {0, 0, 0};
    for (int i = 0; i < 3; i++) {
        CHECK(trace_csv_next(&g_r) == TRACE_CSV_ROW);
        t[i] = trace_csv_sample(&g_r)->t_us;
    }
    CHECK(t[0] == 1000000u && t[1] == 500000u && t[2] == 2000000u);
    trace_csv_close(&g_r);
}

/* gzip input gives exactly the samples of the plain file; progress works. */
static void case_gzip(void)
{
    static char text[1 << 20];
    size_t len = (size_t)snprintf(text, sizeof text, "%s", k_hdr);
    for (int i = 0; i < 20000; i++) {
        len += (size_t)snprintf(text + len, sizeof text - len, "%.4f,%d.5e-3,-%d,0.1,0.2,0.3,9.%d\n", i * 0.0035, i,
                                i % 97, i % 10);
    }
    const char *plain = write_file("big.csv", text);
    char cmd[1200];
    snprintf(cmd, sizeof cmd, "gzip -c '%s' > '%s.gz'", plain, plain);
    CHECK(system(cmd) == 0);
    char gz[600];
    snprintf(gz, sizeof gz, "%s.gz", plain);
    static trace_csv_t rz;
    CHECK(trace_csv_open(&g_r, plain) == 0);
    CHECK(trace_csv_open(&rz, gz) == 0);
    int n = 0, rc1, rc2;
    double last_prog = 0.0;
    while ((rc1 = trace_csv_next(&g_r)) == TRACE_CSV_ROW) {
        rc2 = trace_csv_next(&rz);
        CHECK(rc2 == TRACE_CSV_ROW);
        if (rc2 != TRACE_CSV_ROW) {
            break;
        }
        if (memcmp(trace_csv_sample(&g_r), trace_csv_sample(&rz), sizeof(hal_imu_sample_t)) != 0) {
            fprintf(stderr, "  sample differs\n");
            CHECK(0);
            break;
        }
        double pr = trace_csv_progress(&g_r);
        CHECK(pr >= last_prog && pr <= 1.0);
        last_prog = pr;
        n++;
    }
    CHECK(n == 20000);
    CHECK(rc1 == TRACE_CSV_EOF);
    CHECK(trace_csv_next(&rz) == TRACE_CSV_EOF);
    CHECK(trace_csv_progress(&g_r) == 1.0);
    double pz = trace_csv_progress(&rz);
    CHECK(pz > 0.9 && pz <= 1.0);
    CHECK(trace_csv_close(&g_r) == 0);
    CHECK(trace_csv_close(&rz) == 0);

    /* corrupt gzip: an error, never a silently shorter trace */
    snprintf(cmd, sizeof cmd, "head -c 30000 '%s' > '%s/cut.csv.gz'", gz, g_dir);
    CHECK(system(cmd) == 0);
    CHECK(trace_csv_open(&rz, tmp_path("cut.csv.gz")) == 0);
    int rc;
    while ((rc = trace_csv_next(&rz)) == TRACE_CSV_ROW) {
    }
    CHECK(rc == TRACE_CSV_ERR);
    fprintf(stderr, "  (truncated gz gives: %s)\n", trace_csv_error(&rz));
    CHECK(contains(trace_csv_error(&rz), "cut.csv.gz"));
    trace_csv_close(&rz);
}

/* Writes records through trace_bin_begin/end into a new file PATH. */
static FILE *bin_create(trace_bin_t *b, const char *path, int kind)
{
    FILE *f = fopen(path, "w+b");
    if (f == NULL || trace_bin_begin(b, f, path, kind) != 0) {
        perror(path);
        exit(1);
    }
    return f;
}

static int bin_finish(trace_bin_t *b, FILE *f)
{
    int rc = trace_bin_end(b);
    return fclose(f) != 0 ? -1 : rc;
}

static void case_binary(void)
{
    static trace_bin_t b;
    const char *pi = tmp_path("in.bin");
    const char *po = tmp_path("out.bin");
    FILE *fo;
    hal_imu_sample_t s[3] = {
        {1, {0.1f, -0.2f, 3e-7f}, {1.0f, 2.0f, 9.81f}, {10.0f, 20.0f, -40.0f}, HAL_IMU_MAG_VALID},
        {4294967295u, {NAN, INFINITY, -0.0f}, {0, 0, 0}, {0, 0, 0}, 0},
        {7, {1, 2, 3}, {4, 5, 6}, {7, 8, 9}, 0xA5A5A5A5u},
    };
    fo = bin_create(&b, pi, TRACE_BIN_KIND_IN);
    for (int i = 0; i < 3; i++) {
        CHECK(trace_bin_write_in(&b, &s[i]) == 0);
    }
    trace_bin_result_t res = {0};
    CHECK(trace_bin_write_out(&b, &res) == -1); /* wrong kind */
    CHECK(bin_finish(&b, fo) == 0);
    CHECK(trace_bin_open(&b, pi) == 0);
    CHECK(b.kind == TRACE_BIN_KIND_IN && b.count == 3);
    for (int i = 0; i < 3; i++) {
        hal_imu_sample_t x;
        CHECK(trace_bin_read_in(&b, &x) == 1);
        CHECK(memcmp(&x, &s[i], sizeof x) == 0);
    }
    hal_imu_sample_t y;
    CHECK(trace_bin_read_in(&b, &y) == 0);
    trace_bin_close(&b);
    /* known layout: header 16 bytes, little-endian, 44-byte records */
    FILE *f = fopen(pi, "rb");
    unsigned char raw[16 + 3 * 44];
    CHECK(f != NULL && fread(raw, 1, sizeof raw, f) == sizeof raw && fgetc(f) == EOF);
    fclose(f);
    CHECK(memcmp(raw, "UPTI", 4) == 0);
    CHECK(raw[4] == 1 && raw[5] == 0 && raw[8] == 3 && raw[9] == 0);
    uint32_t crc = hal_trace_crc32(0, raw + 16, 3 * 44);
    CHECK(raw[12] == (crc & 0xff) && raw[15] == (crc >> 24));
    CHECK(raw[16] == 1 && raw[17] == 0); /* t_us of record 0 */
    CHECK(raw[16 + 44] == 0xff && raw[16 + 44 + 3] == 0xff);
    CHECK(hal_trace_crc32(0, (const uint8_t *)"123456789", 9) == 0xCBF43926u);

    /* result records */
    trace_bin_result_t r = {123456789u, {1.0f, -0.5f, 0.25f, 1e-8f}, 0.1f, -1.5f, 3.14159f, {1e-4f, -2e-4f, 3e-4f}, 9u};
    fo = bin_create(&b, po, TRACE_BIN_KIND_OUT);
    CHECK(trace_bin_write_out(&b, &r) == 0);
    CHECK(bin_finish(&b, fo) == 0);
    CHECK(trace_bin_open(&b, po) == 0);
    CHECK(b.kind == TRACE_BIN_KIND_OUT);
    trace_bin_result_t r2;
    CHECK(trace_bin_read_in(&b, &y) == -1); /* wrong kind */
    CHECK(trace_bin_read_out(&b, &r2) == 1 && memcmp(&r, &r2, sizeof r) == 0);
    trace_bin_close(&b);

    /* corruptions */
    struct {
        int off;
        const char *msg;
    } bad[] = {{0, "bad magic"}, {4, "unsupported version"}, {8, "records"}, {20, "CRC mismatch"}};
    for (int i = 0; i < 4; i++) {
        unsigned char c[sizeof raw];
        memcpy(c, raw, sizeof raw);
        c[bad[i].off] ^= 0x01;
        f = fopen(tmp_path("bad.bin"), "wb");
        fwrite(c, 1, sizeof c, f);
        fclose(f);
        CHECK(trace_bin_open(&b, tmp_path("bad.bin")) == -1);
        CHECK(contains(trace_bin_error(&b), bad[i].msg));
    }
    f = fopen(tmp_path("short.bin"), "wb");
    fwrite(raw, 1, sizeof raw - 1, f);
    fclose(f);
    CHECK(trace_bin_open(&b, tmp_path("short.bin")) == -1);
    CHECK(contains(trace_bin_error(&b), "header says 3 records"));

    /* a pipe cannot take a binary trace (the header is rewritten at the
     * end): refused at the start, not after the records */
    int pfd[2];
    CHECK(pipe(pfd) == 0);
    FILE *pw = fdopen(pfd[1], "wb");
    CHECK(trace_bin_begin(&b, pw, "pipe", TRACE_BIN_KIND_IN) == -1);
    CHECK(contains(trace_bin_error(&b), "seekable"));
    fclose(pw);
    close(pfd[0]);
    /* nor an append-only stream: the header would land after the records */
    FILE *fa = fopen(tmp_path("append.bin"), "ab");
    CHECK(fa != NULL && trace_bin_begin(&b, fa, "append.bin", TRACE_BIN_KIND_IN) == -1);
    CHECK(contains(trace_bin_error(&b), "append-only"));
    fclose(fa);
}

/* Fills the stack below the caller with a pattern, so that bytes a callee
 * leaves unwritten show up (they are whatever was there). */
static __attribute__((noinline)) void paint_stack(unsigned char v)
{
    volatile unsigned char pad[8192];
    for (size_t i = 0; i < sizeof pad; i++) {
        pad[i] = v;
    }
}

static __attribute__((noinline)) int write_one_out(trace_bin_t *b, const trace_bin_result_t *r, unsigned char v)
{
    paint_stack(v);
    return trace_bin_write_out(b, r);
}

/* Every byte of an UPTO file is defined: the reserved word of each record
 * is 0, as the emulated MCU writes it (semihost.c), so the host's and the
 * MCU's files are byte-identical. */
static void case_binary_defined(void)
{
    static trace_bin_t b;
    trace_bin_result_t r = {42u, {1.0f, 0.0f, 0.0f, 0.0f}, 0.1f, 0.2f, 0.3f, {1e-3f, 2e-3f, 3e-3f}, 5u};
    const char *p = tmp_path("defined.bin");
    FILE *fo = bin_create(&b, p, TRACE_BIN_KIND_OUT);
    CHECK(write_one_out(&b, &r, 0xA5) == 0);
    CHECK(write_one_out(&b, &r, 0x5A) == 0);
    CHECK(bin_finish(&b, fo) == 0);
    unsigned char raw[16 + 2 * 52];
    FILE *f = fopen(p, "rb");
    CHECK(f != NULL && fread(raw, 1, sizeof raw, f) == sizeof raw && fgetc(f) == EOF);
    fclose(f);
    for (int k = 0; k < 2; k++) {
        const unsigned char *rec = raw + 16 + 52 * k;
        CHECK(rec[44] == 5 && rec[45] == 0 && rec[46] == 0 && rec[47] == 0); /* flags */
        CHECK(rec[48] == 0 && rec[49] == 0 && rec[50] == 0 && rec[51] == 0); /* reserved */
    }
    CHECK(memcmp(raw + 16, raw + 16 + 52, 52) == 0); /* same record, same bytes */
}

/* Result CSV formatting: exact t_s, floats that round-trip. */
static void case_format(void)
{
    trace_bin_result_t r = {4294967295u, {0.999999940f, -1e-30f, 0.1f, -0.0f}, 0.5f, -1.0f,
                            3.0f,        {1e-4f, -2e-4f, 3.33333e-4f},         137u};
    char line[512];
    int n = trace_bin_format_result(line, sizeof line, &r);
    CHECK(n > 0 && (size_t)n == strlen(line) && line[n - 1] == '\n');
    CHECK(strncmp(line, "4294.967295,", 12) == 0);
    CHECK(strstr(line, ",137\n") != NULL);
    /* every float field parses back to the same bits */
    char *p = line;
    float want[10] = {r.q[0],
                      r.q[1],
                      r.q[2],
                      r.q[3],
                      r.roll * 57.2957795130823208768f,
                      r.pitch * 57.2957795130823208768f,
                      r.yaw * 57.2957795130823208768f,
                      r.bias[0],
                      r.bias[1],
                      r.bias[2]};
    p = strchr(p, ',') + 1;
    for (int i = 0; i < 10; i++) {
        char *end;
        float v = strtof(p, &end);
        CHECK(*end == ',');
        CHECK(memcmp(&v, &want[i], sizeof v) == 0);
        p = end + 1;
    }
    r.t_us = 3500;
    trace_bin_format_result(line, sizeof line, &r);
    CHECK(strncmp(line, "0.003500,", 9) == 0);
    CHECK(strcmp(TRACE_BIN_RESULT_CSV_HEADER,
                 "t_s,qw,qx,qy,qz,roll_deg,pitch_deg,yaw_deg,bias_x,bias_y,bias_z,flags\n") == 0);
}

static const char *write_bytes(const char *name, const void *data, size_t n)
{
    const char *p = tmp_path(name);
    FILE *f = fopen(p, "wb");
    if (f == NULL || fwrite(data, 1, n, f) != n) {
        perror(p);
        exit(1);
    }
    fclose(f);
    return p;
}

/* Reads all rows of a file of N bytes; the final status. */
static int read_all_bytes(const char *name, const void *data, size_t n, unsigned long *rows)
{
    const char *p = write_bytes(name, data, n);
    *rows = 0;
    if (trace_csv_open(&g_r, p) != 0) {
        trace_csv_close(&g_r);
        return TRACE_CSV_ERR;
    }
    int rc;
    while ((rc = trace_csv_next(&g_r)) == TRACE_CSV_ROW) {
        (*rows)++;
    }
    trace_csv_close(&g_r);
    return rc;
}

/* A NUL byte inside a line is an error at its line: the text after it
 * would otherwise vanish without a word (C strings end there). */
static void case_nul(void)
{
    static const char row_last[] = "t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z\n"
                                   "0,0,0,0,0,0,9.8\n"
                                   "0.0035,0,0,0,0,0,9.8\0,5,6\n";
    unsigned long n;
    CHECK(read_all_bytes("nul_row.csv", row_last, sizeof row_last - 1, &n) == TRACE_CSV_ERR);
    CHECK(n == 1);
    CHECK(contains(trace_csv_error(&g_r), "nul_row.csv:3: NUL byte at byte 21"));
    static const char hdr[] = "t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z\0,mag_x,mag_y,mag_z\n"
                              "0,0,0,0,0,0,9.8,1,2,3\n";
    CHECK(read_all_bytes("nul_hdr.csv", hdr, sizeof hdr - 1, &n) == TRACE_CSV_ERR);
    CHECK(contains(trace_csv_error(&g_r), "nul_hdr.csv:1: NUL byte"));
    static const char lone[] = "t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z\n0,0,0,0,0,0,9.8\n\0\n";
    CHECK(read_all_bytes("nul_line.csv", lone, sizeof lone - 1, &n) == TRACE_CSV_ERR);
    CHECK(contains(trace_csv_error(&g_r), "nul_line.csv:3: NUL byte at byte 1"));
}

/* The optional wheel_v column [m/s]: valid when finite; empty, NaN, inf
 * are "no measurement"; a bad token or a missing field is an error. */
static void case_wheel_v(void)
{
    const char *p = write_file("wheel.csv", "t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z,wheel_v\n"
                                            "0,0,0,0,0,0,9.8,1.5\n"
                                            "0.002,0,0,0,0,0,9.8,\n"
                                            "0.004,0,0,0,0,0,9.8, nan \n"
                                            "0.006,0,0,0,0,0,9.8,inf\n"
                                            "0.008,0,0,0,0,0,9.8,-0.25\n");
    CHECK(trace_csv_open(&g_r, p) == 0);
    CHECK(trace_csv_has_wheel_v(&g_r) == 1);
    const float want[5] = {1.5f, NAN, NAN, NAN, -0.25f};
    const int valid[5] = {1, 0, 0, 0, 1};
    for (int i = 0; i < 5; i++) {
        CHECK(trace_csv_next(&g_r) == TRACE_CSV_ROW);
        const trace_csv_sample_t *x = trace_csv_row(&g_r);
        CHECK(x->wheel_v_valid == valid[i]);
        CHECK(valid[i] ? x->wheel_v == want[i] : isnan(x->wheel_v));
        CHECK(&x->imu == trace_csv_sample(&g_r));
        CHECK(x->imu.t_us == (uint32_t)(2000 * i) && x->imu.acc[2] == 9.8f);
    }
    CHECK(trace_csv_next(&g_r) == TRACE_CSV_EOF);
    trace_csv_close(&g_r);
    unsigned long n;
    CHECK(read_all("wheel_bad.csv",
                   "t_s,wheel_v,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z\n0,1,0,0,0,0,0,9.8\n"
                   "0.002,fast,0,0,0,0,0,9.8\n",
                   &n) == TRACE_CSV_ERR);
    CHECK(n == 1 && contains(trace_csv_error(&g_r), "wheel_bad.csv:3: bad number 'fast' in column 'wheel_v'"));
    CHECK(read_all("wheel_short.csv",
                   "t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z,wheel_v\n0,0,0,0,0,0,9.8,1\n"
                   "0.002,0,0,0,0,0,9.8\n",
                   &n) == TRACE_CSV_ERR);
    CHECK(n == 1 &&
          contains(trace_csv_error(&g_r), "wheel_short.csv:3: wrong field count: 7 fields, the header has 8"));
    /* without the column: never valid */
    CHECK(trace_csv_open(&g_r,
                         write_file("nowheel.csv", "t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z\n0,0,0,0,0,0,9.8\n")) == 0);
    CHECK(trace_csv_has_wheel_v(&g_r) == 0);
    CHECK(trace_csv_next(&g_r) == TRACE_CSV_ROW);
    CHECK(trace_csv_row(&g_r)->wheel_v_valid == 0 && isnan(trace_csv_row(&g_r)->wheel_v));
    trace_csv_close(&g_r);
}

/* gzip bytes of TEXT (one member), written with zlib's own gzip writer. */
static size_t gz_bytes(const char *text, unsigned char *out, size_t cap)
{
    const char *p = tmp_path("gz_tmp.gz");
    gzFile g = gzopen(p, "wb");
    CHECK(g != NULL && gzputs(g, text) == (int)strlen(text) && gzclose(g) == Z_OK);
    FILE *f = fopen(p, "rb");
    size_t n = f ? fread(out, 1, cap, f) : 0;
    if (f) {
        fclose(f);
    }
    return n;
}

/* Reads all rows of an already open g_r; the final status. */
static int drain(unsigned long *rows)
{
    int rc;
    *rows = 0;
    while ((rc = trace_csv_next(&g_r)) == TRACE_CSV_ROW) {
        (*rows)++;
    }
    return rc;
}

/* .gz is inflated in-process by zlib: no gzip program is needed (PATH is
 * emptied), concatenated members are one stream, corrupt, truncated and
 * trailing non-gzip data are errors, a pipe works (no seeking). */
static void case_gzip_zlib(void)
{
    setenv("PATH", "", 1); /* no `gzip` to run, and nothing else either */
    static unsigned char a[4096], b[4096], both[8192], junk[8192];
    const char *t1 = "t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z\n0,0,0,0,0,0,9.8\n0.002,0,0,0,0,0,9.8\n";
    const char *t2 = "0.004,0,0,0,0,0,9.8\n0.006,1,2,3,4,5,6\n";
    size_t na = gz_bytes(t1, a, sizeof a), nb = gz_bytes(t2, b, sizeof b);
    CHECK(na > 20 && nb > 20);
    unsigned long n;
    CHECK(read_all_bytes("one.csv.gz", a, na, &n) == TRACE_CSV_EOF && n == 2);
    memcpy(both, a, na);
    memcpy(both + na, b, nb);
    CHECK(trace_csv_open(&g_r, write_bytes("two.csv.gz", both, na + nb)) == 0);
    CHECK(drain(&n) == TRACE_CSV_EOF && n == 4);
    CHECK(trace_csv_sample(&g_r)->t_us == 6000 && trace_csv_sample(&g_r)->acc[2] == 6.0f);
    CHECK(trace_csv_progress(&g_r) == 1.0);
    trace_csv_close(&g_r);
    /* data after the member that is not gzip */
    memcpy(junk, a, na);
    memcpy(junk + na, "hello\n", 6);
    CHECK(read_all_bytes("junk.csv.gz", junk, na + 6, &n) == TRACE_CSV_ERR);
    CHECK(contains(trace_csv_error(&g_r), "junk.csv.gz: corrupt gzip data"));
    /* truncated: every cut is an error, never a shorter trace */
    for (size_t cut = 2; cut < na; cut += 3) {
        int rc = read_all_bytes("cut.csv.gz", a, cut, &n);
        CHECK(rc == TRACE_CSV_ERR);
        if (rc != TRACE_CSV_ERR) {
            fprintf(stderr, "  cut at %zu of %zu bytes: rc %d, %lu rows\n", cut, na, rc, n);
            break;
        }
    }
    /* a flipped bit anywhere after the header: an error, or (a flip in the
     * deflate stream's unused padding bits) exactly the same rows */
    CHECK(trace_csv_open(&g_r, write_bytes("good.csv.gz", a, na)) == 0);
    CHECK(drain(&n) == TRACE_CSV_EOF);
    hal_imu_sample_t good = *trace_csv_sample(&g_r);
    trace_csv_close(&g_r);
    int flips_refused = 0;
    for (size_t k = 10; k < na; k++) {
        memcpy(junk, a, na);
        junk[k] ^= 0x10;
        int rc = trace_csv_open(&g_r, write_bytes("flip.csv.gz", junk, na));
        if (rc == 0) {
            rc = drain(&n);
        }
        if (rc == TRACE_CSV_ERR) {
            flips_refused++;
        } else if (n != 2 || memcmp(trace_csv_sample(&g_r), &good, sizeof good) != 0) {
            fprintf(stderr, "  bit flip at byte %zu of %zu gave other data (%lu rows)\n", k, na, n);
            CHECK(0); /* a bit flip changed the data silently */
        }
        trace_csv_close(&g_r);
    }
    CHECK(flips_refused >= (int)(na - 10) - 2);
    /* the magic alone, and an empty member */
    CHECK(read_all_bytes("magic.gz", "\x1f\x8b", 2, &n) == TRACE_CSV_ERR);
    CHECK(contains(trace_csv_error(&g_r), "magic.gz"));
    size_t ne = gz_bytes("", b, sizeof b);
    CHECK(read_all_bytes("empty.csv.gz", b, ne, &n) == TRACE_CSV_ERR);
    CHECK(contains(trace_csv_error(&g_r), "empty.csv.gz:1: empty file"));
    /* through a pipe (not seekable), one byte at a time from a child */
    int pfd[2];
    CHECK(pipe(pfd) == 0);
    fflush(NULL);
    pid_t pid = fork();
    if (pid == 0) {
        close(pfd[0]);
        for (size_t i = 0; i < na + nb; i++) {
            if (write(pfd[1], both + i, 1) != 1) {
                _exit(1);
            }
        }
        _exit(0);
    }
    close(pfd[1]);
    CHECK(trace_csv_open_fd(&g_r, pfd[0], "<pipe>") == 0);
    CHECK(drain(&n) == TRACE_CSV_EOF && n == 4);
    CHECK(trace_csv_progress(&g_r) == -1.0);
    trace_csv_close(&g_r);
    CHECK(fcntl(pfd[0], F_GETFD) != -1); /* the caller's descriptor stays open */
    close(pfd[0]);
    int st = 0;
    waitpid(pid, &st, 0);
    CHECK(WIFEXITED(st) && WEXITSTATUS(st) == 0);
}

/* Traces longer than 2^32 us (71.6 min): t_us wraps like the IMU clock,
 * t_s stays exact. */
static void case_long_time(void)
{
    uint32_t us = 1;
    CHECK(trace_csv_seconds_to_us(4294.967295, &us) == 0 && us == 4294967295u);
    CHECK(trace_csv_seconds_to_us(4294.967296, &us) == 0 && us == 0u);
    CHECK(trace_csv_seconds_to_us(4295.0, &us) == 0 && us == 32704u);
    CHECK(trace_csv_seconds_to_us(86400.0, &us) == 0 && us == (uint32_t)(86400000000ull % 4294967296ull));
    CHECK(trace_csv_seconds_to_us(TRACE_CSV_MAX_T_S, &us) == 0);
    CHECK(trace_csv_seconds_to_us(TRACE_CSV_MAX_T_S * 1.000001, &us) == -1);
    const char *p = write_file("long.csv", "t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z\n"
                                           "4294.9,0,0,0,0,0,9.8\n4295.0,0,0,0,0,0,9.8\n7200.002,0,0,0,0,0,9.8\n");
    CHECK(trace_csv_open(&g_r, p) == 0);
    uint32_t t[3];
    double ts[3];
    for (int i = 0; i < 3; i++) {
        CHECK(trace_csv_next(&g_r) == TRACE_CSV_ROW);
        t[i] = trace_csv_sample(&g_r)->t_us;
        ts[i] = g_r.t_s;
    }
    CHECK((uint32_t)(t[1] - t[0]) == 100000u); /* across the wrap: one 0.1 s step */
    CHECK(t[2] == (uint32_t)(7200002000ull % 4294967296ull));
    CHECK(ts[0] == 4294.9 && ts[2] == 7200.002);
    trace_csv_close(&g_r);
}

int main(int argc, char **argv)
{
    if (argc != 3) {
        fprintf(stderr, "usage: test_trace_csv CASE TMPDIR\n");
        return 2;
    }
    g_dir = argv[2];
    static const struct {
        const char *name;
        void (*fn)(void);
    } cases[] = {{"parse", case_parse},
                 {"permuted", case_permuted},
                 {"no_mag", case_no_mag},
                 {"missing_column", case_missing_column},
                 {"malformed", case_malformed},
                 {"time", case_time},
                 {"gzip", case_gzip},
                 {"binary", case_binary},
                 {"format", case_format},
                 {"binary_defined", case_binary_defined},
                 {"nul", case_nul},
                 {"wheel_v", case_wheel_v},
                 {"gzip_zlib", case_gzip_zlib},
                 {"long_time", case_long_time}};
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        if (strcmp(cases[i].name, argv[1]) == 0) {
            cases[i].fn();
            if (g_fail) {
                fprintf(stderr, "%s: %d check(s) failed\n", argv[1], g_fail);
                return 1;
            }
            printf("%s: ok\n", argv[1]);
            return 0;
        }
    }
    fprintf(stderr, "unknown case '%s'\n", argv[1]);
    return 2;
}
