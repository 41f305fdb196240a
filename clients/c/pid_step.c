/* The paper's step with a PID in C over delta-twin's UDP process data: the same law as
 * clients/python/pid.py, on the encoder angles, commanding the motor voltages.
 *
 *   cc -O2 -o pid_step clients/c/pid_step.c -lm
 *   delta-twin serve scenarios/paper_step.toml --process-data-port 50000 --lockstep &
 *   ./pid_step 50000 $(delta-twin kin ik 200 150 -100 --frame work --json | jq -r '.theta_deg[]')
 *
 * Prints the final angles and the targets (deg) as JSON. */
#include <arpa/inet.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <unistd.h>

#include "delta_twin_pd.h"

static int exchange(int fd, const struct sockaddr_in *to, uint16_t control, uint32_t seq, const double u[3], dt_pd_out *out) {
    uint8_t in[DT_PD_IN_SIZE], ans[256];
    dt_pd_pack(in, control, seq, u);
    if (sendto(fd, in, sizeof in, 0, (const struct sockaddr *)to, sizeof *to) != sizeof in) return -1;
    for (;;) {
        ssize_t n = recv(fd, ans, sizeof ans, 0);
        if (n < 0) return -1;
        if (dt_pd_unpack(ans, (int)n, out) == 0 && out->sequence == seq) return 0;
    }
}

int main(int argc, char **argv) {
    if (argc != 5) {
        fprintf(stderr, "usage: %s PORT THETA1_DEG THETA2_DEG THETA3_DEG\n", argv[0]);
        return 2;
    }
    const double h = 1e-3, kp = 80.0, ki = 800.0, kd = 1.5, supply = 24.0, alpha = h / (0.002 + h);
    double ref[3], integral[3] = {0}, rate[3] = {0}, previous[3], u[3] = {0};
    for (int i = 0; i < 3; i++) ref[i] = atof(argv[2 + i]) * M_PI / 180.0;
    int fd = socket(AF_INET, SOCK_DGRAM, 0);
    struct timeval tv = {5, 0};
    setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
    struct sockaddr_in to = {.sin_family = AF_INET, .sin_port = htons((uint16_t)atoi(argv[1]))};
    inet_pton(AF_INET, "127.0.0.1", &to.sin_addr);
    dt_pd_out s;
    uint32_t seq = 1;
    if (exchange(fd, &to, DT_PD_ENABLE | DT_PD_HOLD, seq, u, &s) != 0) {
        fprintf(stderr, "no answer from the twin\n");
        return 1;
    }
    for (int k = 0; k < 3000; k++) {
        for (int i = 0; i < 3; i++) {
            if (k > 0) rate[i] += alpha * ((s.theta_rad[i] - previous[i]) / h - rate[i]);
            previous[i] = s.theta_rad[i];
            double e = ref[i] - s.theta_rad[i];
            u[i] = kp * e + ki * integral[i] - kd * rate[i];
            if (fabs(u[i]) < supply) integral[i] += e * h;
        }
        if (exchange(fd, &to, DT_PD_ENABLE, ++seq, u, &s) != 0) {
            fprintf(stderr, "no answer at sample %d\n", k);
            return 1;
        }
    }
    close(fd);
    printf("{\"t_s\": %.6f, \"drives_on\": %s, \"final_theta_deg\": [%.6f, %.6f, %.6f], \"theta_ref_deg\": [%.6f, %.6f, %.6f], \"motor_counts\": [%lld, %lld, %lld]}\n",
           s.t_s, (s.status & 1) ? "true" : "false", s.theta_rad[0] * 180 / M_PI, s.theta_rad[1] * 180 / M_PI, s.theta_rad[2] * 180 / M_PI,
           ref[0] * 180 / M_PI, ref[1] * 180 / M_PI, ref[2] * 180 / M_PI, (long long)s.motor_counts[0], (long long)s.motor_counts[1], (long long)s.motor_counts[2]);
    return 0;
}
