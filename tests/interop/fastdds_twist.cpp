// A Fast DDS participant that follows ROS 2's conventions (rt/ topics, dds_ type names,
// the default QoS: reliable, volatile, keep last 10) on loopback only, until SECONDS pass or
// SIGINT/SIGTERM. sub prints each Twist received on rt/cmd_vel; pub writes (0.25, 0.5) at 10 Hz.
#include "TwistPubSubTypes.h"
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <thread>

using namespace eprosima::fastdds::dds;
using namespace eprosima::fastdds::rtps;

static std::atomic<bool> stop{false};

int main(int argc, char** argv) {
    if (argc < 4) { std::fprintf(stderr, "usage: %s sub|pub DOMAIN SECONDS\n", argv[0]); return 2; }
    std::signal(SIGINT, [](int) { stop = true; });
    std::signal(SIGTERM, [](int) { stop = true; });
    bool sub = std::strcmp(argv[1], "sub") == 0;
    int domain = std::atoi(argv[2]);
    double seconds = std::atof(argv[3]);
    DomainParticipantQos pqos;
    pqos.transport().use_builtin_transports = false;
    auto udp = std::make_shared<UDPv4TransportDescriptor>();
    udp->interfaceWhiteList.push_back("127.0.0.1");
    pqos.transport().user_transports.push_back(udp);
    DomainParticipant* dp = DomainParticipantFactory::get_instance()->create_participant(domain, pqos);
    TypeSupport type(new geometry_msgs::msg::dds_::Twist_PubSubType());
    type.register_type(dp);
    Topic* topic = dp->create_topic("rt/cmd_vel", type.get_type_name(), TOPIC_QOS_DEFAULT);
    auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    if (sub) {
        Subscriber* s = dp->create_subscriber(SUBSCRIBER_QOS_DEFAULT);
        DataReaderQos rq = DATAREADER_QOS_DEFAULT;
        rq.reliability().kind = RELIABLE_RELIABILITY_QOS;
        rq.history().kind = KEEP_LAST_HISTORY_QOS; rq.history().depth = 10;
        DataReader* r = s->create_datareader(topic, rq);
        long n = 0; geometry_msgs::msg::dds_::Twist_ msg; SampleInfo info;
        while (!stop && std::chrono::steady_clock::now() < end) {
            while (r->take_next_sample(&msg, &info) == ReturnCode_t::RETCODE_OK)
                if (info.valid_data) { ++n; std::printf("twist %.6f %.6f\n", msg.linear().x(), msg.angular().z()); }
            std::this_thread::sleep_for(std::chrono::milliseconds(5));
        }
        std::fflush(stdout);
        std::fprintf(stderr, "fastdds sub: %ld Twist on rt/cmd_vel\n", n);
    } else {
        Publisher* p = dp->create_publisher(PUBLISHER_QOS_DEFAULT);
        DataWriterQos wq = DATAWRITER_QOS_DEFAULT;
        wq.reliability().kind = RELIABLE_RELIABILITY_QOS;
        wq.history().kind = KEEP_LAST_HISTORY_QOS; wq.history().depth = 10;
        DataWriter* w = p->create_datawriter(topic, wq);
        long n = 0;
        while (!stop && std::chrono::steady_clock::now() < end) {
            geometry_msgs::msg::dds_::Twist_ msg;
            msg.linear().x(0.25); msg.angular().z(0.5);
            w->write(&msg); ++n;
            std::this_thread::sleep_for(std::chrono::milliseconds(100));
        }
        std::fprintf(stderr, "fastdds pub: %ld Twist written\n", n);
    }
    dp->delete_contained_entities();
    DomainParticipantFactory::get_instance()->delete_participant(dp);
    return 0;
}
