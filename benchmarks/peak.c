/* The machine's limits, for the roofline of the fluid loop (make bench):
 *   build/bench/peak [threads=2]
 * prints JSON: the core clock, double-precision mul+add peak in 256-bit
 * vectors (what the fluid loop is compiled to) and in 512-bit vectors, the
 * FMA peak, the cost of vector division and square root, and the memory
 * bandwidth (copy and triad), each on 1 thread and on `threads` threads.
 * Built with the project's flags (-std=c11: no contraction, so a*b+c stays
 * a mul and an add, as in the fluid loop). */
#include <math.h>
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#if defined(__AVX__)
#include <immintrin.h>
#endif

typedef double v4d __attribute__((vector_size(32)));
typedef double v8d __attribute__((vector_size(64)));

/* keeps the compiler from folding a loop away */
static volatile double sink;

static double best_of(int reps, double (*f)(long), long n)
{
    double best = INFINITY;
    for (int r = 0; r < reps; r++) {
        const double t = f(n);
        if (t < best) best = t;
    }
    return best;
}

/* --- the core clock: a chain of dependent integer adds, one cycle each --- */
__attribute__((noinline)) static double clock_chain(long n)
{
    long x = 0, step = n & 1 ? 1 : 3; /* not a constant the compiler could see */
    const double t0 = omp_get_wtime();
    for (long i = 0; i < n; i++) {
#if defined(__x86_64__)
        /* a register operand: some cores fold chains of immediate adds in the renamer */
        __asm__ volatile("add %1, %0\n\tadd %1, %0\n\tadd %1, %0\n\tadd %1, %0\n\t"
                         "add %1, %0\n\tadd %1, %0\n\tadd %1, %0\n\tadd %1, %0\n\t"
                         "add %1, %0\n\tadd %1, %0\n\tadd %1, %0\n\tadd %1, %0\n\t"
                         "add %1, %0\n\tadd %1, %0\n\tadd %1, %0\n\tadd %1, %0\n\t"
                         : "+r"(x)
                         : "r"(step));
#else
        x += i;
#endif
    }
    const double t = omp_get_wtime() - t0;
    sink = (double)x;
    return t;
}
#define CLOCK_ADDS 16

/* the clock now: it moves with the host's load and turbo */
static double ghz_now(long n)
{
    return (double)n * CLOCK_ADDS / best_of(5, clock_chain, n) * 1e-9;
}

/* The chains live in named registers; an empty asm on all of them each
 * iteration keeps the compiler from merging or repacking them (it would,
 * for chains it can prove alike). */
#define BARRIER8(a, b, c, d, e, f, g, h)                                                             \
    __asm__ volatile("" : "+x"(a), "+x"(b), "+x"(c), "+x"(d), "+x"(e), "+x"(f), "+x"(g), "+x"(h))
#define SET(V, x, base)                                                                              \
    for (size_t l = 0; l < sizeof(V) / sizeof(double); l++) x[l] = (base) + 1e-3 * l

/* --- mul+add peak: 8 independent multiply chains and 8 add chains --- */
#define PEAK_BODY(V)                                                                                 \
    V m0, m1, m2, m3, m4, m5, m6, m7, a0, a1, a2, a3, a4, a5, a6, a7, mul, add;                       \
    SET(V, m0, 1.00); SET(V, m1, 1.01); SET(V, m2, 1.02); SET(V, m3, 1.03);                          \
    SET(V, m4, 1.04); SET(V, m5, 1.05); SET(V, m6, 1.06); SET(V, m7, 1.07);                          \
    SET(V, a0, 0.0); SET(V, a1, 0.1); SET(V, a2, 0.2); SET(V, a3, 0.3);                              \
    SET(V, a4, 0.4); SET(V, a5, 0.5); SET(V, a6, 0.6); SET(V, a7, 0.7);                              \
    for (size_t l = 0; l < sizeof(V) / sizeof(double); l++) {                                        \
        mul[l] = 1.0 - 1e-12; /* keeps the products normal for any n */                              \
        add[l] = 1e-9;                                                                               \
    }                                                                                                \
    const double t0 = omp_get_wtime();                                                               \
    for (long i = 0; i < n; i++) {                                                                   \
        BARRIER8(m0, m1, m2, m3, m4, m5, m6, m7);                                                    \
        BARRIER8(a0, a1, a2, a3, a4, a5, a6, a7);                                                    \
        m0 = m0 * mul, m1 = m1 * mul, m2 = m2 * mul, m3 = m3 * mul;                                  \
        m4 = m4 * mul, m5 = m5 * mul, m6 = m6 * mul, m7 = m7 * mul;                                  \
        a0 = a0 + add, a1 = a1 + add, a2 = a2 + add, a3 = a3 + add;                                  \
        a4 = a4 + add, a5 = a5 + add, a6 = a6 + add, a7 = a7 + add;                                  \
    }                                                                                                \
    const double t = omp_get_wtime() - t0;                                                           \
    sink = m0[0] + m1[0] + m2[0] + m3[0] + m4[0] + m5[0] + m6[0] + m7[0] + a0[0] + a1[0] + a2[0] +   \
           a3[0] + a4[0] + a5[0] + a6[0] + a7[0];                                                    \
    return t;

__attribute__((noinline)) static double peak_v4(long n) { PEAK_BODY(v4d) }
#if defined(__AVX512F__)
/* 8 lanes fit a register only with AVX-512: on AVX2 the "x" constraint cannot hold them */
__attribute__((noinline)) static double peak_v8(long n) { PEAK_BODY(v8d) }
#endif
__attribute__((noinline)) static double peak_scalar(long n)
{
    double m0 = 1.0, m1 = 1.001, m2 = 1.002, m3 = 1.003, m4 = 1.004, m5 = 1.005, m6 = 1.006, m7 = 1.007;
    double a0 = 0.0, a1 = 0.5, a2 = 1.0, a3 = 1.5, a4 = 2.0, a5 = 2.5, a6 = 3.0, a7 = 3.5;
    const double mul = 1.0 - 1e-12, add = 1e-9;
    const double t0 = omp_get_wtime();
    for (long i = 0; i < n; i++) {
        BARRIER8(m0, m1, m2, m3, m4, m5, m6, m7);
        BARRIER8(a0, a1, a2, a3, a4, a5, a6, a7);
        m0 *= mul, m1 *= mul, m2 *= mul, m3 *= mul, m4 *= mul, m5 *= mul, m6 *= mul, m7 *= mul;
        a0 += add, a1 += add, a2 += add, a3 += add, a4 += add, a5 += add, a6 += add, a7 += add;
    }
    const double t = omp_get_wtime() - t0;
    sink = m0 + m1 + m2 + m3 + m4 + m5 + m6 + m7 + a0 + a1 + a2 + a3 + a4 + a5 + a6 + a7;
    return t;
}

#if defined(__FMA__)
/* FMA peak: 16 independent fused chains in 256-bit vectors (2 flops a lane) */
__attribute__((noinline)) static double peak_fma4(long n)
{
    v4d c0, c1, c2, c3, c4, c5, c6, c7, d0, d1, d2, d3, d4, d5, d6, d7;
    SET(v4d, c0, 0.0); SET(v4d, c1, 0.1); SET(v4d, c2, 0.2); SET(v4d, c3, 0.3);
    SET(v4d, c4, 0.4); SET(v4d, c5, 0.5); SET(v4d, c6, 0.6); SET(v4d, c7, 0.7);
    SET(v4d, d0, 1.0); SET(v4d, d1, 1.1); SET(v4d, d2, 1.2); SET(v4d, d3, 1.3);
    SET(v4d, d4, 1.4); SET(v4d, d5, 1.5); SET(v4d, d6, 1.6); SET(v4d, d7, 1.7);
    const __m256d mul = _mm256_set1_pd(1.0 - 1e-12), add = _mm256_set1_pd(1e-9);
#define FMA(c) c = (v4d)_mm256_fmadd_pd((__m256d)c, mul, add)
    const double t0 = omp_get_wtime();
    for (long i = 0; i < n; i++) {
        BARRIER8(c0, c1, c2, c3, c4, c5, c6, c7);
        BARRIER8(d0, d1, d2, d3, d4, d5, d6, d7);
        FMA(c0), FMA(c1), FMA(c2), FMA(c3), FMA(c4), FMA(c5), FMA(c6), FMA(c7);
        FMA(d0), FMA(d1), FMA(d2), FMA(d3), FMA(d4), FMA(d5), FMA(d6), FMA(d7);
    }
#undef FMA
    const double t = omp_get_wtime() - t0;
    sink = c0[0] + c1[0] + c2[0] + c3[0] + c4[0] + c5[0] + c6[0] + c7[0] + d0[0] + d1[0] + d2[0] + d3[0] +
           d4[0] + d5[0] + d6[0] + d7[0];
    return t;
}
#endif

/* --- division and square root in 256-bit vectors: 1 chain (latency), 8 chains (throughput) --- */
__attribute__((noinline)) static double div_chain1(long n)
{
    v4d x = {1.3, 1.4, 1.5, 1.6}, c = {2.25, 2.25, 2.25, 2.25};
    const double t0 = omp_get_wtime();
    for (long i = 0; i < n; i++) x = c / x; /* x <-> 2.25/x: never special */
    const double t = omp_get_wtime() - t0;
    sink = x[0];
    return t;
}
__attribute__((noinline)) static double div_chain8(long n)
{
    v4d x0, x1, x2, x3, x4, x5, x6, x7, c = {2.25, 2.25, 2.25, 2.25};
    SET(v4d, x0, 1.30); SET(v4d, x1, 1.31); SET(v4d, x2, 1.32); SET(v4d, x3, 1.33);
    SET(v4d, x4, 1.34); SET(v4d, x5, 1.35); SET(v4d, x6, 1.36); SET(v4d, x7, 1.37);
    const double t0 = omp_get_wtime();
    for (long i = 0; i < n; i++) {
        BARRIER8(x0, x1, x2, x3, x4, x5, x6, x7);
        x0 = c / x0, x1 = c / x1, x2 = c / x2, x3 = c / x3, x4 = c / x4, x5 = c / x5, x6 = c / x6, x7 = c / x7;
    }
    const double t = omp_get_wtime() - t0;
    sink = x0[0] + x1[0] + x2[0] + x3[0] + x4[0] + x5[0] + x6[0] + x7[0];
    return t;
}
/* one vsqrtpd where the build has AVX */
static inline v4d vsqrt(v4d x)
{
#if defined(__AVX__)
    return (v4d)_mm256_sqrt_pd((__m256d)x);
#else
    for (int l = 0; l < 4; l++) x[l] = sqrt(x[l]);
    return x;
#endif
}

/* x = 1.5 sqrt(x) (fixed point 2.25): a sqrt and a mul per link */
__attribute__((noinline)) static double sqrt_chain1(long n)
{
    v4d x = {1.3, 1.4, 1.5, 1.6};
    const double t0 = omp_get_wtime();
    for (long i = 0; i < n; i++) {
        x = vsqrt(x) * 1.5;
    }
    const double t = omp_get_wtime() - t0;
    sink = x[0];
    return t;
}
__attribute__((noinline)) static double sqrt_chain8(long n)
{
    v4d x0, x1, x2, x3, x4, x5, x6, x7;
    SET(v4d, x0, 1.30); SET(v4d, x1, 1.31); SET(v4d, x2, 1.32); SET(v4d, x3, 1.33);
    SET(v4d, x4, 1.34); SET(v4d, x5, 1.35); SET(v4d, x6, 1.36); SET(v4d, x7, 1.37);
    const double t0 = omp_get_wtime();
    for (long i = 0; i < n; i++) {
        BARRIER8(x0, x1, x2, x3, x4, x5, x6, x7);
        x0 = vsqrt(x0) * 1.5, x1 = vsqrt(x1) * 1.5, x2 = vsqrt(x2) * 1.5, x3 = vsqrt(x3) * 1.5;
        x4 = vsqrt(x4) * 1.5, x5 = vsqrt(x5) * 1.5, x6 = vsqrt(x6) * 1.5, x7 = vsqrt(x7) * 1.5;
    }
    const double t = omp_get_wtime() - t0;
    sink = x0[0] + x1[0] + x2[0] + x3[0] + x4[0] + x5[0] + x6[0] + x7[0];
    return t;
}

/* a chain of dependent vector muls: its latency, to take off the sqrt chain's */
__attribute__((noinline)) static double mul_chain1(long n)
{
    v4d x = {1.3, 1.4, 1.5, 1.6}, c = {1.0 - 1e-12, 1.0 - 1e-12, 1.0 - 1e-12, 1.0 - 1e-12};
    const double t0 = omp_get_wtime();
    for (long i = 0; i < n; i++) x = x * c;
    const double t = omp_get_wtime() - t0;
    sink = x[0];
    return t;
}

/* --- the same kernel on every thread at once; returns the slowest thread's time --- */
static double on_threads(int threads, double (*f)(long), long n)
{
    double worst = 0.0;
#pragma omp parallel num_threads(threads) reduction(max : worst)
    {
        double best = INFINITY;
        for (int r = 0; r < 3; r++) {
#pragma omp barrier
            const double t = f(n);
            if (t < best) best = t;
        }
        worst = best;
    }
    return worst;
}

/* --- memory bandwidth: copy and triad over arrays far larger than the caches --- */
static double *A, *B, *C;
static long NMEM;
static double copy_kernel(int threads)
{
    const double t0 = omp_get_wtime();
#pragma omp parallel for schedule(static) num_threads(threads)
    for (long i = 0; i < NMEM; i++) A[i] = B[i];
    return omp_get_wtime() - t0;
}
static double triad_kernel(int threads)
{
    const double s = 1.0000001;
    const double t0 = omp_get_wtime();
#pragma omp parallel for schedule(static) num_threads(threads)
    for (long i = 0; i < NMEM; i++) A[i] = B[i] + s * C[i];
    return omp_get_wtime() - t0;
}
/* the same triad over arrays that stay in one level of the cache (one thread):
 * passes alternate a and b, so that no pass can be skipped */
static double cached_triad_gbs(long len, long bytes_total)
{
    double *a = malloc(len * sizeof(double)), *b = malloc(len * sizeof(double)), *c = malloc(len * sizeof(double));
    if (!a || !b || !c) return 0.0;
    for (long i = 0; i < len; i++) a[i] = 0.0, b[i] = 1.0, c[i] = 2.0;
    const long passes = bytes_total / (24 * len) + 1;
    const double s = 1e-9;
    double best = INFINITY;
    for (int r = 0; r < 5; r++) {
        const double t0 = omp_get_wtime();
        for (long p = 0; p < passes; p++) {
            double *restrict x = p & 1 ? b : a;
            const double *restrict y = p & 1 ? a : b;
            for (long i = 0; i < len; i++) x[i] = y[i] + s * c[i];
        }
        const double t = omp_get_wtime() - t0;
        if (t < best) best = t;
    }
    sink = a[len / 2] + b[len / 3];
    free(a);
    free(b);
    free(c);
    return 24.0 * len * passes / best * 1e-9;
}

static double best_mem(double (*k)(int), int threads)
{
    double best = INFINITY;
    for (int r = 0; r < 6; r++) {
        const double t = k(threads);
        if (t < best) best = t;
    }
    return best;
}

int main(int argc, char **argv)
{
    const int threads = argc > 1 ? atoi(argv[1]) : 2;
    const long nclk = 20000000, npk = 20000000, ndiv = 10000000;

    const double ghz = ghz_now(nclk);

    printf("{\n  \"threads\": %d,\n  \"clock_ghz\": %.4f,\n", threads, ghz);
    /* flops per call of each peak kernel: n iterations x 8 chains x 2 ops x lanes */
    struct {
        const char *name;
        double (*f)(long);
        double flops_per_iter;
    } peaks[] = {
        {"scalar_mul_add", peak_scalar, 16.0},
        {"avx256_mul_add", peak_v4, 64.0},
#if defined(__AVX512F__)
        {"avx512_mul_add", peak_v8, 128.0},
#endif
#if defined(__FMA__)
        {"avx256_fma", peak_fma4, 128.0},
#endif
    };
    for (size_t p = 0; p < sizeof peaks / sizeof peaks[0]; p++) {
        const double t1 = best_of(5, peaks[p].f, npk), tn = on_threads(threads, peaks[p].f, npk);
        const double f1 = peaks[p].flops_per_iter * npk / t1, g = ghz_now(nclk / 4);
        printf("  \"%s\": {\"gflops_1\": %.4f, \"gflops_n\": %.4f, \"clock_ghz\": %.4f, \"flops_per_cycle\": %.4f},\n",
               peaks[p].name, f1 * 1e-9, peaks[p].flops_per_iter * npk / tn * threads * 1e-9, g, f1 / (g * 1e9));
    }
    /* cycles per 256-bit instruction (4 lanes), of the clock measured just before */
    const double cyc = 1.0 / (ghz_now(nclk / 4) * 1e9);
    const double mul_lat = best_of(5, mul_chain1, ndiv) / ndiv / cyc;
    const double div_lat = best_of(5, div_chain1, ndiv) / ndiv / cyc;
    const double div_tp = best_of(5, div_chain8, ndiv) / (8.0 * ndiv) / cyc;
    const double sqrt_lat = best_of(5, sqrt_chain1, ndiv) / ndiv / cyc - mul_lat;
    const double sqrt_tp = best_of(5, sqrt_chain8, ndiv) / (8.0 * ndiv) / cyc;
    printf("  \"ns_vdivpd_throughput\": %.4f,\n  \"ns_vsqrtpd_throughput\": %.4f,\n", div_tp * cyc * 1e9,
           sqrt_tp * cyc * 1e9);
    printf("  \"cycles_vmulpd_latency\": %.3f,\n", mul_lat);
    printf("  \"cycles_vdivpd_latency\": %.3f,\n  \"cycles_vdivpd_throughput\": %.3f,\n", div_lat, div_tp);
    printf("  \"cycles_vsqrtpd_latency\": %.3f,\n  \"cycles_vsqrtpd_throughput\": %.3f,\n", sqrt_lat, sqrt_tp);

    /* 3 x 8 KiB (L1) and 3 x 256 KiB (L2) */
    printf("  \"l1_triad_gbs_1\": %.4f,\n  \"l2_triad_gbs_1\": %.4f,\n", cached_triad_gbs(1024, 2L << 30),
           cached_triad_gbs(32768, 2L << 30));

    NMEM = 1L << 25; /* 3 arrays of 256 MiB */
    A = malloc(NMEM * sizeof(double));
    B = malloc(NMEM * sizeof(double));
    C = malloc(NMEM * sizeof(double));
    if (!A || !B || !C) {
        printf("  \"error\": \"out of memory\"\n}\n");
        return 1;
    }
    /* first touch from the threads that use the pages */
#pragma omp parallel for schedule(static) num_threads(threads)
    for (long i = 0; i < NMEM; i++) {
        A[i] = 0.0;
        B[i] = 1.0;
        C[i] = 2.0;
    }
    const double bytes_copy = 16.0 * NMEM, bytes_triad = 24.0 * NMEM; /* read + write, no write-allocate */
    printf("  \"mem_array_mib\": %.0f,\n", NMEM * 8.0 / (1 << 20));
    printf("  \"copy_gbs_1\": %.4f,\n  \"copy_gbs_n\": %.4f,\n", bytes_copy / best_mem(copy_kernel, 1) * 1e-9,
           bytes_copy / best_mem(copy_kernel, threads) * 1e-9);
    printf("  \"triad_gbs_1\": %.4f,\n  \"triad_gbs_n\": %.4f\n}\n", bytes_triad / best_mem(triad_kernel, 1) * 1e-9,
           bytes_triad / best_mem(triad_kernel, threads) * 1e-9);
    sink = A[NMEM / 2];
    free(A);
    free(B);
    free(C);
    return 0;
}
